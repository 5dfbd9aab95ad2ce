# Is the paper campaign's loading quasi-static at the scale of the sample? The paper
# campaign (campaigns/paper.yaml) at h = 4 (the system-level dynamics are the same at every
# h: the plates' speed rate x H and the packing's wave speed do not scale), 6 seeds, loaded
# to 0.2 % axial strain at six rates, 0.025 1/s (the campaign's) to 0.0005 1/s; the
# gradient of the average contact force over [0, 0.1 %] of the deck's thermo series (and
# over other windows by rate_check.py from curves.csv.gz). The consolidation criteria are the
# campaign's: the residual kinetic energy is judged against the loading velocity, so that a
# slower loading waits for quieter samples. Reproduce:
#   cgscale run docs/results/paper/dynamic/rate_check/rate_check.yaml --out runs
#   cp runs/rate_check/results/{samples.csv,curves.csv.gz} docs/results/paper/dynamic/rate_check/
#   python docs/results/paper/dynamic/rate_check/rate_check.py
campaign: rate_check
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [4]
seeds: 6
sweep:
  loading.axial_strain_rate: [0.025 1/s, 0.01 1/s, 0.005 1/s, 0.0025 1/s, 0.001 1/s, 0.0005 1/s]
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
  axial_strain_rate: 0.025 1/s
  max_axial_strain: 0.002
  lateral_servo: pid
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
  sample_counts: [6]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
