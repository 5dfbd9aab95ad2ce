# The largest safe time step of the loading (issue 21 item 4b): the quasi-static loading of
# the paper study (campaigns/paper.yaml: 0.001 1/s, the plate's ramp) at four time steps,
# numerics.timestep_fraction 0.05, 0.1, 0.2 and 0.3 of the smallest grain's Rayleigh time,
# on the same prepared samples (preparation.timestep_fraction stays 0.1, so every point
# restarts from one stored state per (h, seed) and the comparison is paired): h = 1 and 4,
# 2 seeds, loaded to 0.11 % axial strain (the window [0, 0.1 %] and a tenth more).
# Reproduce:
#   cgscale run docs/results/paper/timestep/timestep.yaml --out runs
#   cp -r runs/timestep/results/points docs/results/paper/timestep/   (samples.csv of each)
#   python docs/results/paper/paired.py docs/results/paper/timestep --reference 0.05 --criterion timestep
campaign: timestep
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 4]
seeds: 2
campaign_seed: 7
sweep:
  numerics.timestep_fraction: [0.05, 0.1, 0.2, 0.3]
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
  max_axial_strain: 0.0011
  lateral_servo: pid
consolidation:
  kinetic_energy_tolerance: 0.1
preparation:
  porosity_control: true
  servo_speed_factor: 5
  timestep_fraction: 0.1
numerics:
  timestep_fraction: 0.1
analysis:
  strain_window: [0.0, 0.001]
  series: thermo
  sample_counts: [2]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
