# Is 0.5 1/s quasi-static for the triaxial study (campaigns/triaxial3d.yaml)? The same
# campaign at half the rate, on the same samples: the preparation does not depend on the
# rate (its criteria are scales of the confinement and the material), so each (h, seed)
# is prepared identically at both rates; h = 1 and 3, 4 seeds, campaign_seed 11 (not the
# study's packings). Table: paired.md, written by rate.py from the report's points.
campaign: triaxial3d_rate
template: triaxial3d_periodic
mode: coarse_grain
rule: exact
scale_factors: [1, 3]
seeds: 4
campaign_seed: 11
sweep:
  loading.axial_strain_rate: [0.5 1/s, 0.25 1/s]
sample:
  width: 0.053 m
  height: 0.053 m
  porosity: 0.37
  radius: {min: 0.001 m, max: 0.002 m}
material:
  density: 2650 kg/m^3
  youngs_modulus: 1 GPa
  poisson_ratio: 0.3
  restitution: 0.5
  friction: 0.5
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.5 1/s
  max_axial_strain: 0.06
preparation:
  friction: 0.3
  servo_speed_factor: 5
numerics:
  timestep_fraction: 0.2
output:
  thermo_strain_interval: 0.0001
  dump_strain_interval: 0.001
analysis:
  strain_window: [0.0, 0.002]
  series: thermo
  sample_counts: [4]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 30 min
