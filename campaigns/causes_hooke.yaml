# What causes the coarse-graining error (docs/results/causes/): (c) the contact law. The
# sample, settings and analysis of campaigns/causes_size.yaml (W 3 x H 6 m) with the linear
# spring-dashpot (hooke) instead of Hertz. k_n = 2.6e6 N/m at h = 1 is the secant stiffness
# F / delta of the Hertz contact of two mean spheres (R* = 0.015 m, E* = E / (2 (1 - nu^2))
# = 1.10 GPa) at the paper campaign's mean overlap (0.71 % of the mean radius, delta =
# 2.1e-4 m): 4/3 E* sqrt(R* delta) = 2.6e6 N/m, so that the mean contact carries its force at
# the same overlap under both laws (measured: 0.77-0.80 % against 0.72 %). k_t is Mindlin's
# ratio of it (the default), the restitution the same 0.5; exact scaling scales k_n with h (a
# stiffness: force / length = h^2 / h), as the Hertz contact's stiffness scales (E fixed, R
# and delta ~ h).
campaign: causes_hooke
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 4]
seeds: 10
sample:
  width: 3 m
  height: 6 m
  porosity: 0.2
  porosity_basis: global
  radius: {distribution: gaussian, min: 0.02 m, max: 0.04 m}
material:
  density: 2650 kg/m^3
  contact: hooke
  normal_stiffness: 2.6e6 N/m
  poisson_ratio: 0.3
  restitution: 0.5
  friction: 1.0
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.025 1/s
  max_axial_strain: 0.01
  lateral_servo: pid
  # the study (docs/results/causes/hooke) was run before the plate's ramp existed: full
  # speed at once; the ramp's default (30 transits of the stiff Hooke grains) would outlast
  # this loading, and the render check refuses it
  ramp_transits: 0
consolidation:
  kinetic_energy_tolerance: 0.1
preparation:
  porosity_control: true
  servo_speed_factor: 5
numerics:
  timestep_fraction: 0.1
analysis:
  strain_window: [0.0, 0.001]
  series: thermo
  sample_counts: [5, 10, 20]
  target_halfwidth: 0.01
  max_seeds: 30
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
