# The paper's study (Section 4, Tables 2 and 3): biaxial compression of a W 6 x H 12 sample
# of disks at porosity 0.2, radii 0.02-0.04 (Gaussian) at h = 1, coarse grained by the
# scale factors of Table 2, 20 samples each: 9 x 20 = 180 runs, 20,371 particles at h = 1
# by the paper's count (about 20,150 with the exact mean disk area).
#
# The paper gives no material, confinement or loading; these are chosen for a dense,
# sand-like assembly that stays quasi-static at every h:
# - quartz sand grains: density 2650 kg/m^3, Poisson's ratio 0.3, inter-particle friction
#   0.5 (a friction angle near 27 degrees, typical of sand grain contacts), restitution 0.5;
# - Young's modulus 100 MPa, not quartz's 70 GPa: the usual DEM softening that keeps the
#   time step affordable. At 100 kPa confinement the Hertz stiffness number
#   (E / p)^(2/3) is 100, so contact overlaps are about 1 % of a radius: grains are still
#   nearly rigid and the assembly's response is dominated by its fabric, not by softness;
# - confining stress 100 kPa, a shallow soil's;
# - axial strain rate 0.01 1/s to 1 % axial strain: the inertial number
#   I = rate x d x sqrt(rho / p) is 1e-4 at h = 1 and 3.9e-4 at h = 4 (largest grains),
#   below 1e-3 everywhere (quasi-static, GDR MiDi 2004); `cgscale expand` shows it per run;
# - the gradient is fitted over the first half of the loading, as the paper's Table 3 is
#   a gradient of the nearly linear part.
campaign: paper
template: biaxial2d
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 2.2, 2.42, 2.662, 2.9282, 3.2210, 3.5430, 4]
seeds: 20
sample:
  width: 6 m
  height: 12 m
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
numerics:
  timestep_fraction: 0.1
analysis:
  strain_window: [0.0, 0.005]
  sample_counts: [5, 10, 20]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
