# The paper's study (Section 4, Tables 2 and 3), quasi-static: biaxial compression of a
# W 6 x H 12 sample of disks at porosity 0.2, radii 0.02-0.04 (Gaussian) at h = 1, coarse
# grained by the scale factors of Table 2, 20 samples each: 9 x 20 = 180 runs (about 20,150
# particles at h = 1; the paper counts 20,371). Header written in full below the keys'
# first run; see docs/results/paper/README.md.
campaign: paper
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 2.2, 2.42, 2.662, 2.9282, 3.2210, 3.5430, 4]
seeds: 20
campaign_seed: 2026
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
  sample_counts: [5, 10, 20]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
