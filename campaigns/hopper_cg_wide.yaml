# Coarse graining through a slot (issue 23 item 4), the wide slot: D / d = 20 at h = 1
# (d = 5 mm, D = 10 cm), in the silo of campaigns/hopper_beverloo.yaml (0.3 m wide, 3 cm
# thick, filled to about 0.25 m): its h = 1 runs repeat that campaign's at this width with
# other seeds. h = 1 to 3 under four rules with gravity as each rule says
# (`gravity.scaling: rule`: the exact laws scale it by 1/h, SPA, Sakai's CGM and
# liggghts_pfm keep it; liggghts_pfm's runs are then the exact laws' with g kept: with
# `scaling: kept`, `cgscale expand` gives exact and liggghts_pfm the same run ids). The h = 1
# runs serve all four rules (one run per seed). Seeds are added where an h's mean rate is
# not within +-3 % (95 %), up to 24. docs/results/hopper/cg.py reads the report.
campaign: hopper_cg_wide
template: hopper3d
mode: coarse_grain
rule: [exact, sakai_cgm, spa, liggghts_pfm]
scale_factors: [1, 1.5, 2, 3]
seeds: 6
campaign_seed: 232
silo: {width: 0.3 m, thickness: 0.03 m, orifice: 0.1 m, fill_height: 0.25 m}
particles: {radius: 0.0025 m}
material: {density: 2500 kg/m^3, youngs_modulus: 10 MPa, friction: 0.5, wall_friction: 0.5}
gravity: {g: 9.81 m/s^2, scaling: rule}
discharge: {settle_time: 0.4 s, duration: 0.35 s}
analysis:
  strain_window: [0.1, 0.3]
  sample_counts: [6]
  target_halfwidth: 0.03
  max_seeds: 24
execution:
  workers: 2
  timeout: 1 h
