# Rules as an axis: the same coarse-grained biaxial test (the smoke sample, W 1.2 x H 2.4 m,
# about 800 particles at h = 1) run under four scaling rules at h = 1, 1.5 and 2, 6 samples
# each: 4 x 3 x 6 = 72 runs, a few minutes on 2 cores (`cgscale run campaigns/rules.yaml`).
#
# What differs between the rules in this deck: the time step (exact and modified_interaction
# h, sakai_cgm h^(3/2), spa 1) and the theory value of the force measure (exact h^2, sakai_cgm
# and spa h^3, modified_interaction h). Stiffness, density and the loading are the same
# under every rule. results/rules.csv and fig_rules_error_vs_scale.png compare the errors
# per rule; cost.csv and fig_cost_vs_scale.png compare what each rule costs.
campaign: rules
template: biaxial2d
mode: coarse_grain
rule: [exact, sakai_cgm, spa, modified_interaction]
scale_factors: [1, 1.5, 2]
seeds: 6
sample:
  width: 1.2 m
  height: 2.4 m
  porosity: 0.2
  radius: {distribution: gaussian, min: 0.02 m, max: 0.04 m}
material:
  density: 2650 kg/m^3
  youngs_modulus: 100 MPa
  poisson_ratio: 0.3
  restitution: 0.5
  friction: 0.5
loading:
  confining_stress: 100 kPa
  axial_strain_rate: 0.01 1/s
  max_axial_strain: 0.01
# docs/results/rules was made on samples tested as consolidated (bulk porosity about 0.16,
# recorded in its state.md); kept so, so that it can be recomputed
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
