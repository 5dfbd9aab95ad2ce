# The triaxial test in 3D, coarse grained (issue 22 item 4): polydisperse spheres (radii
# 1-2 mm in 5 classes of equal number) in a cell periodic in x, y and z, dense: compressed
# isotropically to 100 kPa at the friction 0.3 (porosity about 0.39-0.40), densified by the
# porosity control at a lower friction to 0.373 (the target 0.37 plus the aim 0.003), the
# friction then restored to 0.5; loaded axially at 0.5 1/s to 6 % with both lateral stresses
# held. (At the friction 0.1 the compression alone gives 0.367 at h = 1 but scatters past the
# band at h = 3, 47 spheres: the control only densifies, so the start must be looser.)
# 2,140 spheres at h = 1 (a cell of about 13 mean diameters once compressed), down to 47 at
# h = 3: how far coarse graining keeps each triaxial measure. Results and what they answer:
# docs/results/triaxial3d/README.md.
# - E 1 GPa under 100 kPa: mean overlap 0.7 % of the radius (the 2D paper study's); restitution
#   0.5, Hertz-Mindlin with tangential history, no rolling resistance;
# - quasi-static by measurement: halving the rate (0.25 1/s) changes no measure by more than
#   its interval (docs/results/triaxial3d/rate/); inertial number 2.4e-4 at h = 1;
# - the window of the gradients, [0, 0.2 %] of axial strain, spans many transits of the
#   packing's wave across the cell (`window_transits` in samples.csv);
# - thermo every 0.01 % of strain (20 points in the window), the contact dump every 0.1 %;
# - campaign_seed 3: packings of their own (the rate campaign's are campaign_seed 11).
campaign: triaxial3d
template: triaxial3d_periodic
mode: coarse_grain
rule: exact
scale_factors: [1, 1.5, 2, 2.5, 3]
seeds: 20
campaign_seed: 3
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
  sample_counts: [5, 10, 20]
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 30 min
