# The paper campaign's coarse-graining comparison under a quasi-static loading: h = 1, 2 and
# 4, 6 seeds each, at 0.001 1/s (the top plate at 0.012 m/s, 25 times slower than the
# campaign's; rate_check.yaml shows the h = 4 gradient no longer changing between 0.001 and
# 0.0005 1/s) to 0.15 % axial strain, all else as campaigns/paper.yaml (the consolidation's
# kinetic-energy criterion is relative to the loading velocity, so these samples start
# quieter). Does the signed bias at h = 2 and 4 depend on the rate? Reproduce:
#   cgscale run docs/results/paper/dynamic/rate_check/slow.yaml --out runs
#   cp -r runs/slow/results/* docs/results/paper/dynamic/rate_check/slow/
#   python docs/results/paper/dynamic/rate_check/rate_check.py
campaign: slow
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 4]
seeds: 6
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
  max_axial_strain: 0.0015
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
