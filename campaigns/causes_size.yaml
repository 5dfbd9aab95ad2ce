# What causes the coarse-graining error (docs/results/causes/): (b) the sample size.
# The paper campaign's material, loading and state (campaigns/paper.yaml: E 2 GPa, friction
# 1.0, 100 kPa, 0.025 1/s to 1 %, porosity 0.2 wall to wall, PID lateral walls) in a sample
# of W 3 x H 6 m, a quarter of the paper's 6 x 12 m (docs/results/paper/dynamic/, whose h = 1, 2, 4
# samples are the other size). Smaller samples cannot be held at this state: at W 2 x H 4 m
# (h = 4: 8 mean diameters across, 140 particles) 5 of the first 10 samples at h = 4 could not
# be densified to 0.2 (they stalled at 0.204-0.205: the loose layer along the walls is most
# of such a sample), and a size whose samples fail selectively would bias the comparison.
# The gradient is that of the nearly linear part, [0, 0.1 %] of axial strain, of the deck's
# thermo series (every 0.01 %; docs/results/paper/dynamic/windows.md: R^2 0.98 there, 0.71 over
# [0, 0.5 %] where the sample flows plastically).
# Seeds: 10, then added at each h (adaptive seeding) towards a 1 % half-width of the mean
# signed error, at most 30: the budget of one session on 2 cores (the 1 % is out of reach:
# the spread per sample of these samples is about 10 %, growing like h).
campaign: causes_size
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 4]
seeds: 10
sample:
  width: 3 m
  height: 6 m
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
  max_axial_strain: 0.01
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
  sample_counts: [5, 10, 20]
  target_halfwidth: 0.01
  max_seeds: 30
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
