# A variant of campaigns/paper.yaml, run once: its results and what they say are in
# docs/results/paper/prep_gain/README.md (one criterion broken: two first axial stresses).
# The paper's study (Section 4, Tables 2 and 3), quasi-static: biaxial compression of a
# W 6 x H 12 m sample of disks at porosity 0.2, radii 0.02-0.04 m (Gaussian) at h = 1, coarse
# grained by the scale factors of Table 2, 20 samples each: 9 x 20 = 180 runs (about 20,150
# particles at h = 1; the paper counts 20,371 with the mean radius). Results and what they
# answer: docs/results/paper/README.md. The same sample, material and preparation as the
# dynamic study before it (docs/results/paper/dynamic/paper.yaml, whose header justifies
# them: E 2 GPa, friction 1.0, 100 kPa, porosity control, PID lateral walls); what differs:
# - the loading is quasi-static by measurement: 0.001 1/s, at which halving the rate changes
#   the mean gradient by +0.15 % [-3.0, +3.3] on the same prepared samples
#   (docs/results/paper/rate/); the plate accelerates over 30 bar-wave transits (the
#   template's default `loading.ramp_transits`), so its start is no impact;
# - the window [0, 0.2 %] spans about 12 transits of the packing's wave at h = 1
#   (`window_transits` in samples.csv; the issue asks at least 10), and the loading ends at
#   0.21 %, the window and a twentieth (five thermo rows past its end);
# - the loading's time step is 0.2 of the smallest grain's Rayleigh time: on the same
#   prepared samples the loading's gradient at 0.2 is within 1 % of the one at 0.05, pooled
#   over h (docs/results/paper/timestep/); the preparation's is 0.3, with the walls' gain
#   lowered to hold their correction per step (the template's preparation_servo_gain, 5 x
#   0.2 / 0.3): at 0.3 with the gain of 0.2 one sample's wall went into a limit cycle and two
#   were left half as stiff (docs/results/paper/prep_fast/, the run that found it);
# - campaign_seed 2029: packings of their own, none shared with an earlier study (2026 the
#   study prepared at 0.2, 2027 rate_fast, 2028 the run at 0.3 with the gain of 0.2;
#   docs/results/paper/prep_gain/quasistatic.md checks it from the committed campaign files).
# Run at commit 329c3a6: cgscale run docs/results/paper/prep_gain/paper.yaml --out runs
campaign: paper
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 2.2, 2.42, 2.662, 2.9282, 3.2210, 3.5430, 4]
seeds: 20
campaign_seed: 2029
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
  max_axial_strain: 0.0021
  lateral_servo: pid
consolidation:
  kinetic_energy_tolerance: 0.1
preparation:
  porosity_control: true
  servo_speed_factor: 5
  timestep_fraction: 0.3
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
