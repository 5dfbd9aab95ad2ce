name: spa
title: Similar particle assembly (SPA)
citation: >-
  Kuwagi, K., Takano, K. and Horio, M. (2000), The similar particle assembly (SPA)
  model, an approach to large-scale discrete element (DEM) simulation (ref. [11] of the
  paper); the paper, Section 3.1.1, Eqs. (6)-(10).
base: {length: 1, density: 0, time: 1}
overrides:
  # Eq. (9): every interaction force (contact, fluid, cohesive) h^3 times the original.
  force: 3
  # Eq. (8): gravity enters unscaled, so the body force is h^3 rho g.
  gravity: 0
  # The paper: "no scaling is applied to the term of dt".
  time_step: 0
  # Forces are computed with the physical properties of the original particles.
  stiffness: 0
  damping_coefficient: 0
  damping_parameter: 0
  surface_energy_density: 0
reading: >-
  The model as its authors state it, which the paper shows to be self-contradictory:
  lengths h and velocities 1 (Eq. 10) imply time h, yet forces are h^3 and dt is not
  scaled. The time base h is the paper's reading of the velocity congruity of Eq. (10);
  the overrides are the authors' claims. The paper's correction (force h^2) is the
  exact rule.
