name: modified_interaction
title: Modified interaction laws (Thakur et al., linear reading)
citation: >-
  Thakur, S. C., Ooi, J. Y. and Ahmadian, H. (2016), Scaling of discrete element model
  parameters for cohesionless and cohesive solid, Powder Technology 293, 130-137 (ref.
  [19] of the paper); the paper, Section 3.3, Eq. (31).
base: {length: 1, density: 0, time: 1}
overrides:
  # Eq. (31), f0 = A R / (6 s^2) with the separation s taken as unscaled: f0 ~ R.
  cohesive_force: 1
  # The reading extended to every interaction force: proportional to R.
  contact_force: 1
reading: >-
  Interaction forces proportional to the particle radius, as Eq. (31) suggests when the
  separation distance is not scaled (the linear of Thakur's three options; the
  quadratic one, Eq. 32, is the exact rule, and the cubic one, Eq. 33, ignores the
  dimension of g). Body forces follow their dimensions.
