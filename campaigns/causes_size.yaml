# What causes the coarse-graining error (docs/results/causes/): (b) the sample size.
# The paper campaign's material, loading and state (campaigns/paper.yaml: E 2 GPa, friction
# 1.0, 100 kPa, 0.025 1/s, porosity 0.2 wall to wall, PID lateral walls) in samples of width
# 2 and 3 m at the paper's aspect H = 2 W; the paper's own 6 x 12 m is the third size
# (docs/results/paper/, its h = 1, 2, 4 samples). At h = 4 the 2 m sample is about 8 mean
# diameters wide (about 140 particles). A 1.5 m sample was tried first: at h = 4 (6
# diameters, 79 particles) one of two samples could not be densified to 0.2 (it stalled at
# 0.216: the loose wall layer is most of such a sample), and a size whose samples fail
# selectively would bias the comparison.
# Seeds: 10, then added at each h (adaptive seeding) towards a 1 % half-width of the mean
# signed error, at most 20: the budget of one session on 2 cores (the 1 % is out of reach
# at h = 4 on these sizes: the spread per sample grows like N^-1/2 ~ h).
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
  strain_window: [0.0, 0.005]
  sample_counts: [5, 10]
  target_halfwidth: 0.01
  max_seeds: 20
sweep:
  - {sample.width: 2 m, sample.height: 4 m}
  - {sample.width: 3 m, sample.height: 6 m}
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
