name: bierwisch
title: Dimensionless analysis (Bierwisch et al.)
citation: >-
  Bierwisch, C., Kraft, T., Riedel, H. and Moseler, M. (2009), Three-dimensional
  discrete element models for the granular statics and dynamics of powders in cavity
  filling, Journal of the Mechanics and Physics of Solids 57, 10-31 (ref. [16] of the
  paper); the paper, Section 3.2, Eqs. (29)-(30).
# Their base quantities: length h, density 1 and Young's modulus 1 (energy density
# dissipation rates unaffected); the engine solves for the time exponent.
base: {length: 1, density: 0, youngs_modulus: 0}
overrides: {}
reading: >-
  Pi_1 = w/(R E), Pi_2 = gamma_n/(R sqrt(rho E)), Pi_3 = kappa_t/(R E) kept, so w,
  gamma_n and kappa_t scale with R (Eq. 30). With E fixed the time exponent solves to 1:
  as the paper notes, an equivalent form of the exact rule.
