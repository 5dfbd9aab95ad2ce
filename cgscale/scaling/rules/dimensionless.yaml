name: dimensionless
title: Dimensionless analysis (Poeschel)
citation: >-
  Poeschel, T., Saluena, C. and Schwager, T. (2001), Scaling properties of granular
  materials, Physical Review E 64, 011308 (ref. [14] of the paper); the paper,
  Section 3.2, Eqs. (18)-(28).
base: {length: 1, density: 0, time: 1/2}
overrides: {}
reading: >-
  delta_0 ~ h and t_0 ~ sqrt(h) with the density kept: the elastic constant B (a stress)
  then scales with h and the dissipative constant A (a time) with sqrt(h), as the paper
  derives from the dimensions. Every other factor follows from the dimensions.
