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

# The deck rendered from in.biaxial2d.j2 (every *.j2 not starting with _ is rendered to
# the run directory under its name without .j2), and the marker its screen must show for
# a run to count as complete.
deck: in.biaxial2d
completion: {marker: loading_done}
# Files a finished run must have written, besides screen.txt and log.liggghts.
outputs: [contacts.dump, particles_start.dump, particles_end.dump]

# The force measures the deck reports, and the quantity (and convention) whose
# factor gives their theory value.
force_measures:
  average_contact_force: {quantity: contact_force, plane: false,
    doc: "mean normal contact force between spheres (3D force of a monolayer, factor h^2 under exact)"}
  average_contact_force_2d: {quantity: contact_force, plane: true,
    doc: "the same per unit thickness, as PFC2D reports it (paper Eq. 35, factor h under exact)"}

parameters:
  # ---- the sample (system level: kept in coarse_grain, scaled in exact)
  width:              {quantity: length, level: system, from: sample.width, doc: "sample width W"}
  height:             {quantity: length, level: system, from: sample.height, doc: "sample height H"}
  porosity:           {quantity: porosity, level: system, from: sample.porosity, doc: "target 2D porosity"}
  box_margin:         {unit: "1", level: system, from: const.0.25,
                       doc: "box margin beyond the sample, as a fraction of W (x) or H (y)"}
  plate_overhang:     {unit: "1", level: system, from: const.0.2,
                       doc: "wall plates overhang the sample by this fraction of W or H (< box_margin)"}
  # ---- the particles (particle level)
  radius_min:         {quantity: length, level: particle, from: sample.radius.min}
  radius_max:         {quantity: length, level: particle, from: sample.radius.max}
  radius_mean:        {quantity: length, level: particle, from: derived.radius_mean,
                       doc: "mean of the Gaussian before truncation"}
  radius_std:         {quantity: length, level: particle, from: derived.radius_std,
                       doc: "standard deviation of the Gaussian before truncation"}
  thickness:          {quantity: length, level: particle, from: derived.thickness,
                       doc: "t = 2 r_max: box z extent, plate depth; stresses are force / (length x t)"}
  growth_ratio:       {unit: "1", level: particle, from: derived.growth_ratio,
                       doc: "final / initial radius of the radius growth (the packing's 1 / g)"}
  density:            {quantity: density, level: particle, from: material.density}
  youngs_modulus:     {quantity: youngs_modulus, level: particle, from: material.youngs_modulus}
  poisson_ratio:      {quantity: poisson_ratio, level: particle, from: material.poisson_ratio}
  restitution:        {quantity: restitution, level: particle, from: material.restitution}
  friction:           {quantity: friction, level: particle, from: material.friction}
  wall_friction:      {quantity: friction, level: particle, from: material.wall_friction}
  # ---- numerics (particle level: tied to particle size)
  timestep:           {quantity: time_step, level: particle, from: derived.timestep,
                       doc: "numerics.timestep_fraction x Rayleigh time of the smallest particle"}
  neighbor_skin:      {quantity: length, level: particle, from: derived.neighbor_skin,
                       doc: "neighbour skin, half the smallest radius"}
  adapt_interval:     {unit: "1", level: particle, from: const.10,
                       doc: "steps between radius updates during growth"}
  growth_chunks:      {unit: "1", level: particle, from: const.5,
                       doc: "growth split into this many runs so neighbour lists see the radii"}
  # ---- loading (system level)
  confining_stress:   {quantity: confining_stress, level: system, from: loading.confining_stress}
  axial_strain_rate:  {quantity: strain_rate, level: system, from: loading.axial_strain_rate}
  max_axial_strain:   {quantity: strain, level: system, from: loading.max_axial_strain}
  servo_velocity:     {quantity: velocity, level: system, from: derived.servo_velocity,
                       doc: "speed limit of the stress-controlled walls, sigma_c / sqrt(rho E)"}
  servo_gain:         {unit: "1", level: system, from: const.5,
                       doc: "proportional gain kp of the stress-controlled walls"}
  loading_gain:       {unit: "1", level: system, from: const.10,
                       doc: "kp of the top wall while loading (it saturates at the loading velocity)"}
  unreachable_factor: {unit: "1", level: system, from: const.1000,
                       doc: "the top wall's target while loading, over sigma_c W t (never reached)"}
  # ---- phases and output (system level)
  growth_duration:    {quantity: time, level: system, from: derived.growth_duration}
  consolidation_max_duration: {quantity: time, level: system, from: derived.consolidation_max_duration}
  check_interval:     {quantity: time, level: system, from: derived.check_interval,
                       doc: "consolidation criteria checked at this interval"}
  loading_duration:   {quantity: time, level: system, from: derived.loading_duration,
                       doc: "max_axial_strain / axial_strain_rate"}
  thermo_interval:    {quantity: time, level: system, from: derived.thermo_interval,
                       doc: "output.thermo_strain_interval / axial_strain_rate"}
  dump_interval:      {quantity: time, level: system, from: derived.dump_interval,
                       doc: "output.dump_strain_interval / axial_strain_rate"}
  stress_tolerance:   {unit: "1", level: system, from: consolidation.stress_tolerance}
  kinetic_energy_tolerance: {unit: "1", level: system, from: consolidation.kinetic_energy_tolerance}
