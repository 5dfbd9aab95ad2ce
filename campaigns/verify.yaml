# `cgscale verify campaigns/verify.yaml`: the exact-scaled twin (mode exact, every length
# and the time step times h) must reproduce the h = 1 run. About 200 particles, 3 seeds,
# h = 1 and 2: six short runs, well under a minute on 2 cores.
campaign: verify
template: biaxial2d
mode: exact               # verify forces exact anyway: the whole system scaled by h
rule: exact               # scaling rule, see `cgscale rules`
scale_factors: [1, 2]
seeds: 3
sample:
  width: 0.6 m
  height: 1.2 m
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
  max_axial_strain: 0.005
# exact-scaling twins compare the same preparation at every h: the porosity control is
# off (its probes would only add steps)
preparation:
  porosity_control: false
numerics:
  timestep_fraction: 0.1  # of the Rayleigh time of the smallest particle
analysis:
  strain_window: [0.0, 0.005]
  sample_counts: [3]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 10 min
