# The paper's study (Section 4, Tables 2 and 3): biaxial compression of a W 6 x H 12 sample
# of disks at porosity 0.2, radii 0.02-0.04 (Gaussian) at h = 1, coarse grained by the
# scale factors of Table 2, 20 samples each: 9 x 20 = 180 runs, 20,371 particles at h = 1
# by the paper's count (about 20,150 with the exact mean disk area).
#
# The paper gives no material, confinement or loading; these are chosen for a dense,
# sand-like assembly tested in a controlled state at every h:
# - every sample is tested at porosity 0.2 wall to wall (`porosity_basis: global`: the
#   paper's packings are generated to 0.2 in the W x H box, PFC2D's porosity), brought there
#   by the porosity control (README, "Porosity control") and failed if it cannot be;
# - grains: density 2650 kg/m^3 (quartz), Poisson's ratio 0.3, restitution 0.5;
# - Young's modulus 2 GPa, not quartz's 70 GPa (the usual DEM softening), but stiff enough
#   that the mean contact overlap at 100 kPa is 0.7 % of the mean radius (at most 1 %;
#   measured 0.71-0.72 % at every h, 3.2 % the largest): the grains are nearly rigid
#   and the sample's response is its fabric's, not its softness'. The earlier 100 MPa gave
#   4.8 % (a 20 times softer regime);
# - contact friction 1.0: discs without rolling resistance must be rough for the loosest
#   state they hold under 100 kPa to be as loose as 0.2. Measured wall to wall at E = 2 GPa:
#   0.195 / 0.203 / 0.207 at friction 0.5 / 0.7 / 1.0 (2.4 x 4.8 m, servo growth), 0.1986 at
#   0.8 and 0.2008 / 0.2022 at 1.0 (this geometry, h = 2 / 4, this preparation): at 0.5 a
#   porosity of 0.2 is not reachable at all (the runs fail, saying so);
# - confining stress 100 kPa, a shallow soil's;
# - axial strain rate 0.025 1/s to 1.15 % axial strain: the inertial number
#   I = rate x d x sqrt(rho / p) is 2.4e-4 at h = 1 and 9.8e-4 at h = 4 (mean diameters),
#   at most 1e-3 everywhere (quasi-static, GDR MiDi 2004; `cgscale expand` shows it per
#   run). The stiffer grains shorten the time step 4.5 times (Rayleigh time ~ E^-1/2), but
#   the wave transit time that sets the preparation shrinks with it, and the faster loading
#   the inertial number allows (0.025 instead of 0.01 1/s) pays for most of the rest: the
#   steps per run are about those of the 100 MPa study (see docs/results/paper/README.md);
# - preparation: the servo plates move at up to 5 times sigma_c / sqrt(rho E) while the
#   sample is consolidated (they stand still while the grains grow), and consolidation ends
#   when the stresses are within 2 % and the load-bearing grains' kinetic energy is below
#   10 % of what they would have moving at the loading velocity (their rms velocity below a
#   third of it; the loading's own velocity field has a third of that energy): on these
#   stiff samples the residual vibration decays slowly (rms 0.08-0.2 m/s for the last 40 %
#   of a consolidation at 0.01), and waiting for it would make the preparation longer than
#   the loading; `state.md` records the ratio each sample was tested at;
# - lateral walls in loading: `lateral_servo: pid` (speed limit 4 rate W, integral gain
#   c / (3 W)). The proportional servo, limited to sigma_c / sqrt(rho E) = 0.043 m/s, is
#   too slow for these stiff, dilating samples at 0.025 1/s: in the previous study the
#   lateral stress rose to 1.17 / 1.27 / 1.54 sigma_c at 0.25 / 0.5 / 1 % axial strain (at
#   every h alike), so it was not a constant-confinement test. With the PID law it stays at
#   1.005 sigma_c on average (0.97-1.07) at h = 1, 2 and 4 (`state.md` and the curves record
#   it per run);
# - the gradient is fitted over the nearly linear part of the loading, as the paper's Table 3
#   is: the first 0.1 % of axial strain, from the deck's thermo series (every 1/100 of the
#   loading, 0.0115 % of strain; the contact dump's exact mean, every 0.0575 %, has 2 points
#   there). Beyond about 0.1 % these loose samples deform in stick-slip events after the
#   plate's impact: over [0, 0.5 %], the window before, the fits' mean R^2 is 0.73, over
#   [0, 0.1 %] 0.98 (docs/results/paper/windows.md gives both and more). The loading runs on
#   to 1.15 % so that the curves show the plastic part too, and so that the loading is at
#   least as long as the longest preparation of an h = 1 sample (at most 34,980 steps in the
#   study to 1 %, whose loading had 31,800: 5 of its 20 h = 1 samples spent more than half
#   their steps preparing; 1.15 % is 36,570 steps). Not yet quasi-static at the scale of
#   the sample: docs/results/paper/README.md, "Caveat".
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
  max_axial_strain: 0.0115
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
execution:
  workers: 2
  mpi_ranks: 1
  timeout: 2 h
