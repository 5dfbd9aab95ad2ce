# expect-key: analysis.series
# expect-text: 'exact' is not a series of the primary measure average_contact_force; valid: dump, thermo
campaign: smoke
template: biaxial2d
mode: coarse_grain        # coarse_grain: domain kept, particles enlarged by h; exact: whole system scaled by h
rule: exact               # scaling rule, see `cgscale rules`
scale_factors: [1, 2]
seeds: 3                  # a count, or a list of integers
sample:
  width: 1.2 m
  height: 2.4 m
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
numerics:
  timestep_fraction: 0.1  # of the Rayleigh time of the smallest particle
analysis:
  strain_window: [0.0, 0.005]
  sample_counts: [5, 10, 20]
  series: exact
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 30 min
