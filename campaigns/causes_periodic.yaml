# What causes the coarse-graining error (docs/results/causes/): (a) the walls. The sample,
# settings and analysis of campaigns/causes_size.yaml (W 3 x H 6 m) in the wall-free
# periodic cell (templates/biaxial2d_periodic: stresses from the pair virial, the cell
# lengths servo-controlled, the lateral one by the same PID law as the walls). Without walls
# there is no loose layer along them: at friction 1.0 the cell holds 0.190-0.197 at its
# loosest (measured: 0.196 at 3 x 6 m, 0.191 and 0.194 at 1.5 x 3 m, h = 1), not the 0.2 of
# the walled samples, whose bulk (more than 2 largest diameters from the walls) is at
# 0.193-0.197 (docs/results/paper/dynamic/state.md). The cell is tested at 0.192: a target every
# sample can be brought to (looser ones densified), within 0.005 of the walled bulk.
campaign: causes_periodic
template: biaxial2d_periodic
mode: coarse_grain
rule: exact
scale_factors: [1, 2, 4]
seeds: 10
sample:
  width: 3 m
  height: 6 m
  porosity: 0.192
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
