# Rules as an axis where they really differ: the rules study of rules.yaml with the linear
# contact law (material.contact: hooke). Its constants k_n, k_t (N/m) and the damping
# coefficients (N s/m) are deck parameters of their own quantities, so every rule scales
# them its way at h = 2: k_n x2 under exact and modified_interaction, x1 under sakai_cgm and
# spa (original properties), x4 under dimensionless; the time step follows each rule too.
# So, unlike with Hertz contacts from E (which every rule keeps), the rules simulate
# different systems, and the system-level measures (deviator stress, volumetric strain:
# what coarse graining must preserve, theory factor 1) tell which keeps the h = 1 answer.
# 5 rules x 3 h x 6 samples = 90 runs (`cgscale run campaigns/rules_hooke.yaml`).
#
# k_n = 2e6 N/m: each contact carries about sigma_c d t = 100 kPa x 0.06 m x 0.08 m = 480 N,
# an overlap of 0.24 mm, 0.8 % of the mean radius: stiff enough for a quasi-static
# granular test, the regime a DEM study would pick.
campaign: rules_hooke
template: biaxial2d
mode: coarse_grain
rule: [exact, sakai_cgm, spa, dimensionless, modified_interaction]
scale_factors: [1, 1.5, 2]
seeds: 6
sample:
  width: 1.2 m
  height: 2.4 m
  porosity: 0.2
  radius: {distribution: gaussian, min: 0.02 m, max: 0.04 m}
material:
  density: 2650 kg/m^3
  contact: hooke           # the linear spring-dashpot: each rule scales k_n, k_t and the damping its way
  normal_stiffness: 2e6 N/m  # at h = 1: mean overlap about 0.8 % of the mean radius under 100 kPa
  poisson_ratio: 0.3       # sets the default k_t = k_n 2 (1 - nu) / (2 - nu)
  restitution: 0.5
  friction: 0.5
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.01 1/s
  max_axial_strain: 0.01
# docs/results/rules/hooke was made on samples tested as consolidated (recorded in its
# state.md); kept so, so that it can be recomputed
preparation:
  porosity_control: false
numerics:
  timestep_fraction: 0.1  # of the Rayleigh time of the smallest particle, at h = 1
analysis:
  strain_window: [0.0, 0.005]
  sample_counts: [3, 6]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 30 min
