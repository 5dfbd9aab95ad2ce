# Beverloo's law at h = 1 (issue 23 item 3): the slot silo of templates/hopper3d discharged
# through four slot widths, D / d = 6, 10, 15 and 20 (d = 5 mm), three samples each, so
# that docs/results/hopper/beverloo.py fits W = C rho_b sqrt(g) T (D - k d)^(3/2) with
# intervals of C and k. The silo is 0.3 m wide (the widest slot leaves 10 cm on either
# side), 3 cm thick (the slot's length: 6 diameters) and filled to about 0.25 m; the rate is
# the slope over [0.1, 0.3] s after the opening, while the bed is still higher than the
# slot is wide. (Filled to 0.12 m, the widest slot drained the silo to half by 0.3 s and its
# rate fell from 2.6 to 2.0 kg/s within the window: not a steady flow. beverloo.py checks
# every run's steadiness: the rate over the window's two halves.)
campaign: hopper_beverloo
template: hopper3d
mode: coarse_grain
rule: exact
scale_factors: [1]
seeds: 3
campaign_seed: 23
sweep:
  silo.orifice: [0.03 m, 0.05 m, 0.075 m, 0.1 m]
silo: {width: 0.3 m, thickness: 0.03 m, orifice: 0.05 m, fill_height: 0.25 m}
particles: {radius: 0.0025 m}
material: {density: 2500 kg/m^3, youngs_modulus: 10 MPa, friction: 0.5, wall_friction: 0.5}
gravity: {g: 9.81 m/s^2, scaling: kept}
discharge: {settle_time: 0.4 s, duration: 0.35 s}
analysis:
  strain_window: [0.1, 0.3]
  sample_counts: [3]
execution:
  workers: 2
  timeout: 1 h
