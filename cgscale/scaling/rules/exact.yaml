name: exact
title: Exact scaling laws
citation: >-
  Feng, Y. T. and Owen, D. R. J. (2014), Discrete element modelling of large scale
  particle systems - I: exact scaling laws, Computational Particle Mechanics 1, 159-168
  (refs. [6, 7] of the paper); the paper, Section 2, Eq. (5) and Table 1.
# Scale factors of three base quantities, as exponents of h. Every other
# quantity's factor follows from its dimension.
base: {length: 1, density: 0, time: 1}
overrides: {}
reading: >-
  As the paper states it: lambda_L = h, lambda_T = h, lambda_rho = 1, so force h^2,
  stress, strain and energy densities 1, and the time step h (the same number of
  steps as the original system).
