# A flat-bottomed silo with a slot orifice, discharging under gravity (issue 23). The silo
# is a box W wide, T thick (front and back walls: the slot's length) and tall enough for its
# fill; the bottom is two plates leaving the slot of width D in the middle, closed by a gate
# while LIGGGHTS pours the spheres in (insert/pack) and they settle. Then the gate goes, the
# silo drains, and the spheres that fell below the orifice are deleted, so the run gets
# cheaper as it drains. Measured: the discharge rate (the slope of the mass that has left
# against the time since the opening, over the campaign's analysis window, a window of
# steady flow while the fill is still high), the bulk density at the opening, and the
# settled bed's porosity and coordination. Beverloo: W = C rho_b sqrt(g) T (D - k d)^(3/2).
schema: 1
description: >-
  Spheres poured into a flat-bottomed silo with a slot orifice, settled under gravity with
  the orifice closed, then discharged; the discharge rate and the settled state are measured.
deck: in.hopper3d
completion: {marker: discharge_done, failure: run_failed, particles_may_leave: true}
outputs: [contacts.dump, bed.dump]
phases: {filling: 1, discharge: 2}

keys:
  silo:
    help: the silo at h = 1
    keys:
      width: {unit: m, gt: 0, help: "inner width W (across the slot)"}
      thickness: {unit: m, gt: 0, help: "inner thickness T, between the front and back walls: the slot's length"}
      orifice: {unit: m, gt: 0, help: "slot width D"}
      fill_height: {unit: m, gt: 0, help: "height of the settled bed, about"}
  particles:
    keys:
      radius: {unit: m, gt: 0}
  material:
    keys:
      density: {unit: kg/m^3, gt: 0}
      youngs_modulus: {unit: Pa, gt: 0}
      poisson_ratio: {unit: "1", gt: 0, lt: 0.5, default: 0.3}
      restitution: {unit: "1", gt: 0, le: 1, default: 0.5}
      friction: {unit: "1", ge: 0, default: 0.5}
      wall_friction: {unit: "1", ge: 0, default: 0.5}
      rolling_friction:
        unit: "1"
        ge: 0
        default: 0.0
        help: "rolling resistance coefficient (LIGGGHTS rolling_friction epsd2); 0: none"
  gravity:
    keys:
      g: {unit: m/s^2, gt: 0, default: 9.81}
      scaling:
        choices: [kept, rule]
        default: kept
        help: "kept: g at every h (the real silo); rule: scaled as the rule says (exact: g / h)"
  discharge:
    keys:
      settle_time: {unit: s, gt: 0, help: "settling with the gate closed, after the pour"}
      duration: {unit: s, gt: 0, help: "discharge time after the opening"}
  numerics:
    keys:
      timestep_fraction: {unit: "1", gt: 0, le: 0.5, default: 0.1, help: "of the Rayleigh time"}

checks:
  - key: silo.orifice
    require: silo.orifice < silo.width
    message: "the slot ({silo.orifice:g} m) must be narrower than the silo ({silo.width:g} m)"

parameters:
  width:        {quantity: length, level: system, from: silo.width}
  thickness:    {quantity: length, level: system, from: silo.thickness}
  orifice:      {quantity: length, level: system, from: silo.orifice}
  fill_height:  {quantity: length, level: system, from: silo.fill_height}
  radius:       {quantity: length, level: particle, from: particles.radius}
  skin:         {quantity: length, level: particle, from: 0.4 * particles.radius}
  density:      {quantity: density, level: particle, from: material.density}
  youngs_modulus: {quantity: youngs_modulus, level: particle, from: material.youngs_modulus}
  poisson_ratio: {quantity: poisson_ratio, level: particle, from: material.poisson_ratio}
  restitution:  {quantity: restitution, level: particle, from: material.restitution}
  friction:     {quantity: friction, level: particle, from: material.friction}
  wall_friction: {quantity: friction, level: particle, from: material.wall_friction}
  rolling_friction: {quantity: friction, level: particle, from: material.rolling_friction}
  g_kept:       {quantity: gravity, level: system, from: gravity.g, when: gravity.scaling == 'kept'}
  g_rule:       {quantity: gravity, level: particle, from: gravity.g, when: gravity.scaling == 'rule'}
  settle_time:  {quantity: time, level: system, from: discharge.settle_time}
  duration:     {quantity: time, level: system, from: discharge.duration}
  timestep:
    quantity: time_step
    level: particle
    from: numerics.timestep_fraction * rayleigh_time(particles.radius, material.density, material.youngs_modulus, material.poisson_ratio)

render_checks:
  - require: orifice > 2.5 * 2 * radius
    message: "the slot is {orifice / (2 * radius):.2g} diameters wide: it clogs at once (at least 2.5)"

steps:
  thermo: ceil_steps(duration / (200 * timestep))
  # the settling is gravity-driven: a rule that scales g (the exact laws: g / h) stretches its
  # time by sqrt(g / g_applied), so that the bed settles as far as at h = 1 (the pour's fall
  # and the bed's creep both go as sqrt(length / g)); with g kept the factor is exactly 1
  settle: >-
    ceil_steps(settle_time * sqrt(keys.gravity.g / (g_rule if keys.gravity.scaling == 'rule' else g_kept))
               / (thermo * timestep)) * thermo
  discharge: ceil_steps(duration / (thermo * timestep)) * thermo
  # the last fifth of the discharge tells a clogged slot from a flowing one
  tail: ceil_steps(0.2 * discharge / thermo) * thermo
  flow: discharge - tail

run:
  timestep: timestep
  planned_steps: settle + discharge
  # the pour: solid fraction 0.3 of the region above the floor to twice the bed's height
  particles: 0.3 * (width - 2 * radius) * (thickness - 2 * radius) * (2 * fill_height - 2 * radius) / (4 / 3 * pi * radius ** 3)

thermo:
  Step: {}
  phase: {}
  Time: {quantity: time}
  Atoms: {}
  ke: {quantity: energy}
  t_open: {quantity: time}
  m_silo: {quantity: mass}
  m_out: {quantity: mass}
  rho_b: {quantity: density}

curve:
  phase_column: phase
  phase: discharge
  start: {marker: opened, step: step, steps: n_discharge}
  x: time_since_opening
  columns:
    time_since_opening: t_open
    discharged_mass: m_out
    mass_in_silo: m_silo
    bulk_density: rho_b
  order: [step, time_since_opening, discharged_mass, mass_in_silo, bulk_density]

state:                    # the settled bed, at the opening
  marker: opened
  particles: bed.dump
  cell: {xlo: xlo, xhi: xhi, ylo: ylo, yhi: yhi, zlo: zlo, zhi: zhi}
  walls: [xlo, xhi, ylo, yhi, zlo, zhi]
  bulk_margin: 1
  porosity: bed_porosity
  contacts: {file: contacts.dump, id1: "c_pgl[1]", id2: "c_pgl[2]", overlap: "c_pgl[4]"}
  steps:
    preparation: opened.step
    loading: discharge_done.step - opened.step
  marker_values:
    # 1: the flow stopped with the silo not empty (the last fifth moved less than 0.1 % of
    # the fill out, more than 5 % still in): a finding, recorded, not a failure
    clogged: discharge_done.clogged

measures:
  discharge_rate:
    quantity: mass_flow_rate
    level: system
    unit: kg                # of its series, the discharged mass: the rate is in kg/s
    doc: >-
      the slope of the discharged mass against the time since the opening, over the
      campaign's analysis window (strain_window: a time window, s)
    gradient: {x: time_since_opening, series: {thermo: discharged_mass}}
  bulk_density:
    quantity: density
    level: system
    unit: kg/m^3
    doc: the settled bed's mass over its volume (W T times the top sphere's height), at the opening
    value: {x: time_since_opening, at: 0.0, series: {thermo: bulk_density}}
