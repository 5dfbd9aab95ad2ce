# Coarse graining through a slot (issue 23 item 4), the narrow slot: D / d = 10 at h = 1
# (d = 5 mm, D = 5 cm), the material and the spheres of campaigns/hopper_beverloo.yaml in a
# silo half as wide (0.15 m: 5 cm beside the slot; filled to about 0.2 m, still above the
# width at the window's end). h = 1 to 3 under four rules with gravity as each rule says
# (`gravity.scaling: rule`: the exact laws scale it by 1/h, SPA, Sakai's CGM and
# liggghts_pfm keep it; liggghts_pfm's runs are then the exact laws' with g kept: with
# `scaling: kept`, `cgscale expand` gives exact and liggghts_pfm the same run ids). The h = 1
# runs serve all four rules (one run per seed). Seeds are added where an h's mean rate is
# not within +-3 % (95 %), up to 24; at D / (h d) = 3.3 (h = 3) the slot clogs in some runs:
# a finding, counted in state.csv. docs/results/hopper/cg.py reads the report.
campaign: hopper_cg_narrow
template: hopper3d
mode: coarse_grain
rule: [exact, sakai_cgm, spa, liggghts_pfm]
scale_factors: [1, 1.5, 2, 3]
seeds: 6
campaign_seed: 231
silo: {width: 0.15 m, thickness: 0.03 m, orifice: 0.05 m, fill_height: 0.2 m}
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
