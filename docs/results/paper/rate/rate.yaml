# Is the paper study's quasi-static loading slow enough (issue 21 item 4a)? Its loading
# (0.001 1/s, the plate's ramp, the window [0, 0.2 %]: about 12 transits of the packing's
# wave at h = 1, samples.csv `window_transits`) against the same loading at half the rate, on
# the same prepared samples (the preparation does not depend on the loading: one stored
# state per (h, seed), so the comparison is paired): h = 1 and 4, 2 seeds, loaded to 0.22 %
# (the window and a tenth more), the loading's time step 0.2 of the Rayleigh time (the
# time-step campaign, ../timestep/, shows it within its criterion), the preparation's 0.1.
# campaign_seed 7 and the preparation are the time-step campaign's: the same prepared
# samples (bit for bit; its states were reused by linking runs/rate/prepared to
# runs/timestep/prepared, which changes no number).
# Reproduce:
#   cgscale run docs/results/paper/rate/rate.yaml --out runs   (optionally after
#   mkdir -p runs/rate && ln -s ../timestep/prepared runs/rate/prepared)
#   cp -r runs/rate/results/points docs/results/paper/rate/   (samples.csv of each)
#   python docs/results/paper/paired.py docs/results/paper/rate --reference "0.001 1/s" --criterion rate
campaign: rate
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 4]
seeds: 2
campaign_seed: 7
sweep:
  loading.axial_strain_rate: [0.001 1/s, 0.0005 1/s]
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
  timestep_fraction: 0.1
numerics:
  timestep_fraction: 0.2
analysis:
  strain_window: [0.0, 0.002]
  series: thermo
  sample_counts: [2]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
