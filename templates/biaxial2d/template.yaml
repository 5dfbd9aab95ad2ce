# The 2D-restricted biaxial compression test of the paper (Section 4).
#
# Every number the deck uses is a parameter declared here: the quantity it is
# (its dimension comes from cgscale's quantity catalogue) or its unit, its level
# (particle: tied to particle size or the contact model; system: a property of
# the experiment) and the source of its h = 1 value: a campaign key or a value
# derived by cgscale.deck.parameters. The scaling engine multiplies each value by
# the factor of its quantity under the campaign's rule; in mode coarse_grain the
# system-level ones are kept.
description: >-
  Biaxial compression of a monolayer of spheres centred in the plane z = 0
  (2D-restricted, Hertz contacts with tangential history): radius growth and
  consolidation to the confining stress, then axial loading at a constant strain
  rate with servo-controlled lateral walls.

# The force measures the deck reports, and the quantity (and convention) whose
# factor gives their theory value.
force_measures:
  average_contact_force: {quantity: contact_force, plane: false,
    doc: "mean normal contact force between spheres (3D force of a monolayer, factor h^2 under exact)"}
  average_contact_force_2d: {quantity: contact_force, plane: true,
    doc: "the same per unit thickness, as PFC2D reports it (paper Eq. 35, factor h under exact)"}

parameters:
  width:              {quantity: length, level: system, from: sample.width, doc: sample width W}
  height:             {quantity: length, level: system, from: sample.height, doc: sample height H}
  porosity:           {quantity: porosity, level: system, from: sample.porosity, doc: target 2D porosity}
  radius_min:         {quantity: length, level: particle, from: sample.radius.min}
  radius_max:         {quantity: length, level: particle, from: sample.radius.max}
  radius_mean:        {quantity: length, level: particle, from: derived.radius_mean,
                       doc: mean of the Gaussian before truncation}
  radius_std:         {quantity: length, level: particle, from: derived.radius_std,
                       doc: standard deviation of the Gaussian before truncation}
  density:            {quantity: density, level: particle, from: material.density}
  youngs_modulus:     {quantity: youngs_modulus, level: particle, from: material.youngs_modulus}
  poisson_ratio:      {quantity: poisson_ratio, level: particle, from: material.poisson_ratio}
  restitution:        {quantity: restitution, level: particle, from: material.restitution}
  friction:           {quantity: friction, level: particle, from: material.friction}
  confining_stress:   {quantity: confining_stress, level: system, from: loading.confining_stress}
  axial_strain_rate:  {quantity: strain_rate, level: system, from: loading.axial_strain_rate}
  max_axial_strain:   {quantity: strain, level: system, from: loading.max_axial_strain}
  timestep:           {quantity: time_step, level: particle, from: derived.timestep,
                       doc: numerics.timestep_fraction x Rayleigh time of the smallest particle}
  growth_duration:    {quantity: time, level: system, from: derived.growth_duration}
  consolidation_max_duration: {quantity: time, level: system, from: derived.consolidation_max_duration}
  loading_duration:   {quantity: time, level: system, from: derived.loading_duration,
                       doc: max_axial_strain / axial_strain_rate}
  stress_tolerance:   {unit: "1", level: system, from: consolidation.stress_tolerance}
  kinetic_energy_tolerance: {unit: "1", level: system, from: consolidation.kinetic_energy_tolerance}
