name: sakai_cgm
title: Coarse grain model (CGM) of Sakai et al.
citation: >-
  Sakai, M. and Koshizuka, S. (2009), Large-scale discrete element modeling in
  pneumatic conveying, Chemical Engineering Science 64, 533-539; Sakai, M., Takahashi,
  H., Pain, C. C., Latham, J.-P. and Xiang, J. (2012), Study on a large-scale discrete
  element model for fine particles in a fluidized bed, Advanced Powder Technology 23,
  673-681 (refs. [12, 13] of the paper); the paper, Section 3.1.2, Eqs. (11)-(17).
base: {length: 1, density: 0, time: 1}
overrides:
  # Eq. (11): contact, drag and body forces h^3 (h^3 simultaneous binary collisions).
  contact_force: 3
  fluid_force: 3
  body_force: 3
  # Eq. (11): the body force is h^3 m_O g with g unscaled.
  gravity: 0
  # Eqs. (12)-(15): the van der Waals force h^2, from equal potential energy.
  van_der_waals_force: 2
  # All physical properties of the original particles are used, so k_CGM = k_O ...
  stiffness: 0
  damping_coefficient: 0
  # ... and Eq. (17): dt_CGM = h^(3/2) dt_O, from dt ~ sqrt(m/k) with m h^3, k 1.
  time_step: 3/2
reading: >-
  The forces as the authors derive them (Eq. 11), with the paper's correction of the
  time-step relation (Eq. 17 instead of Eq. 16, since k_CGM = k_O). The time base h
  follows the SPA velocity congruity the model builds on.
