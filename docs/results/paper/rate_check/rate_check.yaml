# Is the paper campaign's loading quasi-static at the scale of the sample? The paper
# campaign (campaigns/paper.yaml) at h = 4 (the system-level dynamics are the same at every
# h: the plates' speed rate x H and the packing's wave speed do not scale), 3 seeds, loaded
# to 0.1 % axial strain at three rates; the gradient of the average contact force over
# [0, 0.1 %] of the deck's thermo series. Reproduce:
#   cgscale run docs/results/paper/rate_check/rate_check.yaml --out runs
# (samples.csv here is its results/samples.csv).
analysis:
  sample_counts:
  - 2
  series: thermo
  strain_window:
  - 0
  - 0.001
campaign: rate_check
consolidation:
  kinetic_energy_tolerance: 0.1
execution:
  mpi_ranks: 1
  timeout: 2 h
  workers: 2
loading:
  axial_strain_rate: 0.025 1/s
  confining_stress: 100 kPa
  lateral_servo: pid
  max_axial_strain: 0.001
material:
  density: 2650 kg/m^3
  friction: 1.0
  poisson_ratio: 0.3
  restitution: 0.5
  youngs_modulus: 2 GPa
mode: coarse_grain
numerics:
  timestep_fraction: 0.1
preparation:
  porosity_control: true
  servo_speed_factor: 5
rule: exact
sample:
  height: 12 m
  porosity: 0.2
  porosity_basis: global
  radius:
    distribution: gaussian
    max: 0.04 m
    min: 0.02 m
  width: 6 m
scale_factors:
- 4
seeds: 3
sweep:
  loading.axial_strain_rate:
  - 0.025 1/s
  - 0.0025 1/s
  - 0.00083 1/s
template: biaxial2d
