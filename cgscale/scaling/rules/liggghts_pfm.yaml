name: liggghts_pfm
title: LIGGGHTS-PFM's coarsegraining command (parcels by geometric similarity)
citation: >-
  ParticulateFlow/LIGGGHTS-PFM, doc/coarsegraining.txt and src/coarsegraining.cpp (read at
  commit d075b977, 2024-01-23), which cite Radl, S., Radeke, C., Khinast, J. G. and
  Sundaresan, S. (2011), Parcel-based approach for the simulation of gas-particle flows,
  Proc. 8th Int. Conf. on CFD in Oil & Gas, Metallurgical and Process Industries, and
  Bierwisch et al. (2009) (ref. [16] of the paper); not one of the paper's rules, the one
  the most used coarse-graining DEM code applies.
# `coarsegraining cg` multiplies the input radii (templates, `set diameter`) and the
# neighbor skin and bin size by cg and keeps density, Young's modulus, Poisson's ratio,
# restitution and friction: parcels are the original particles enlarged, their contacts
# computed from the enlarged radii (the Hertz model has no cg factor:
# src/normal_model_hertz.h), so lengths h, density and time h follow (force h^2 at the
# same relative overlap). What it leaves alone is what differs from the exact laws:
base: {length: 1, density: 0, time: 1}
overrides:
  # fix gravity holds no cg: g is the original one (the exact laws scale it by 1/h)
  gravity: 0
  # hooke/stiffness: k_n = cg kn, gamma_n = gamman / cg, gamma_n,abs = cg^2 gamma_n
  # (src/global_properties.cpp:576-648, as the base gives), but kt, gammat, gammat_abs
  # unscaled: a tangential stiffness given as a number stays
  tangential_stiffness: 0
reading: >-
  The code scales lengths (radii, skin, bin size) by cg and nothing of the material, so a
  Hertz contact's force between parcels at the same relative overlap and velocity is h^2
  times the original's, as the exact laws give; gravity is not scaled (fix gravity holds no
  cg), and of hooke/stiffness's parameters kn (h), gamma_n (1/h) and gamma_n,abs (h^2) are,
  but the tangential stiffness kt is not. The time step is the user's (the code never sets
  it): taken here as the base's h, the step a stable Rayleigh or Hertz time allows. Every
  model whose cg consistency the code does not vouch for (hooke, hertz/stiffness, the
  cohesion and rolling models, the drag and heat fixes) stops the run with an error unless
  `model_check warn` is given; radius distributions are refused for cg > 1, and radii read
  from a data file are used as written (they must be the enlarged ones).
