# Is 0.002 1/s quasi-static? Halving it to 0.001 1/s on the same prepared samples (the paper
# study's preparation, window and time steps; h = 1 and 4, 4 seeds; campaign_seed 2027: packings
# of no committed study): whether the quasi-static study's loading could be halved (issue 21).
# Results: docs/results/paper/rate_fast/README.md.
campaign: rate_fast
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 4]
seeds: 4
campaign_seed: 2027
sweep:
  loading.axial_strain_rate: [0.002 1/s, 0.001 1/s]
sample:
  width: 6 m
  height: 12 m
  porosity: 0.2
  porosity_basis: global
  radius: {distribution: gaussian, min: 0.02 m, max: 0.04 m}
material:
  density: 2650 kg/m^3
  youngs_modulus: 2 GPa
  poisson_ratio: 0.3
  restitution: 0.5
  friction: 1.0
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.001 1/s
  max_axial_strain: 0.0022
  lateral_servo: pid
consolidation:
  kinetic_energy_tolerance: 0.1
preparation:
  porosity_control: true
  servo_speed_factor: 5
  timestep_fraction: 0.2
numerics:
  timestep_fraction: 0.2
analysis:
  strain_window: [0.0, 0.002]
  series: thermo
  sample_counts: [4]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
