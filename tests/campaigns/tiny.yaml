# About 200 particles: the real-LIGGGHTS test of the biaxial deck.
campaign: tiny
template: biaxial2d
mode: coarse_grain        # coarse_grain: domain kept, particles enlarged by h; exact: whole system scaled by h
rule: exact               # scaling rule, see `cgscale rules`
scale_factors: [1]
seeds: 1
sample:
  width: 0.6 m
  height: 1.2 m
  porosity: 0.2
  radius: {distribution: gaussian, min: 0.02 m, max: 0.04 m}
material:
  density: 2650 kg/m^3
  youngs_modulus: 100 MPa
  poisson_ratio: 0.3
  restitution: 0.5
  friction: 0.5
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.01 1/s
  max_axial_strain: 0.01
# tested as consolidated: the porosity control has tests of its own (tests/test_porosity_control.py)
preparation:
  porosity_control: false
numerics:
  timestep_fraction: 0.1  # of the Rayleigh time of the smallest particle
analysis:
  strain_window: [0.0, 0.005]
  sample_counts: [5, 10, 20]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 30 min
