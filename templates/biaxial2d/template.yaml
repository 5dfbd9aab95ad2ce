# The 2D-restricted biaxial compression test of the paper (Section 4).
#
# The template describes itself: the campaign keys it accepts (keys, checks), every number
# the deck uses (parameters: its quantity or unit, its level and the expression of its
# h = 1 value over the campaign keys), the step plan, the thermo columns and their
# quantities, how a run's loading curve is built and what the statistics measure. The
# scaling engine multiplies each parameter by the factor of its quantity under the
# campaign's rule; in mode coarse_grain the system-level ones are kept. Expressions may
# call the functions of derive.py beside this file and of cgscale.physics.
schema: 1
description: >-
  Biaxial compression of a monolayer of spheres centred in the plane z = 0
  (2D-restricted, Hertz or linear contacts with tangential history): radius growth and
  consolidation to the confining stress, then axial loading at a constant strain
  rate with servo-controlled lateral walls.

# The deck rendered from in.biaxial2d.j2 (every *.j2 not starting with _ is rendered to
# the run directory under its name without .j2), and the marker its screen must show for
# a run to count as complete.
deck: in.biaxial2d
completion: {marker: loading_done, failure: run_failed}
# The preparation, a deck of its own (rendered from in.biaxial2d_prepare.j2): growth and
# consolidation, ending in the LIGGGHTS restart file `state` and the marker. Its key is the
# hash of that deck and the `inputs` it reads, so nothing of the loading or the analysis
# enters it; cgscale stores the state once per key (OUT/<campaign>/prepared/<key>/ or
# execution.prepared_cache) and every run's loading deck starts from it (read_restart).
prepare:
  deck: in.biaxial2d_prepare
  state: prepared.restart
  marker: prepared
  inputs: [particles.data, bottom.stl, left.stl, right.stl, top.stl]
# Files a finished run must have written, besides screen.txt and log.liggghts.
outputs: [contacts.dump, particles_start.dump, particles_end.dump]

# The deck's phases: the value of its thermo column `phase` in each (markers
# `CGSCALE growth_done`, `consolidation_done`, `loading_start`, `loading_done` between them).
phases: {growth: 1, consolidation: 2, loading: 3}

# ---------------------------------------------------------------- campaign keys
# A leaf has a unit (a quantity: "100 kPa" or a bare SI number) or a type (integer,
# string, bool) or choices; no default means required; gt/ge/lt/le bound it.
keys:
  sample:
    help: the sample at h = 1
    keys:
      width: {unit: m, gt: 0, help: sample width W}
      height: {unit: m, gt: 0, help: sample height H}
      porosity: {unit: "1", gt: 0, lt: 1, help: "target 2D porosity of the packing cgscale generates"}
      porosity_basis:
        choices: [bulk, global]
        default: bulk
        help: >-
          the porosity samples.csv and state.md report as `porosity`: bulk (more than 2
          largest diameters from every wall) or global (wall to wall)
      radius:
        help: particle radii at h = 1
        keys:
          distribution: {choices: [gaussian, uniform], default: gaussian}
          min: {unit: m, gt: 0, help: smallest radius}
          max: {unit: m, gt: 0, help: largest radius}
          mean: {unit: m, gt: 0, default: null,
                 help: "gaussian only: mean before truncation; default (min + max) / 2"}
          std: {unit: m, gt: 0, default: null,
                help: "gaussian only: standard deviation before truncation; default (max - min) / 6"}
  material:
    help: the particle material (and the walls')
    keys:
      contact:
        choices: [hertz, hooke]
        default: hertz
        help: >-
          contact law: hertz (Hertz-Mindlin from E and nu, with tangential history) or hooke
          (the linear spring-dashpot of PFC2D: normal_stiffness, tangential_stiffness, damping
          from the restitution)
      density: {unit: kg/m^3, gt: 0}
      youngs_modulus: {unit: Pa, gt: 0, default: null, help: "Young's modulus E (hertz: required)"}
      poisson_ratio: {unit: "1", gt: -1, lt: 0.5,
                      help: "nu (hertz; hooke: sets the default tangential stiffness)"}
      normal_stiffness: {unit: N/m, gt: 0, default: null,
                         help: "hooke: normal spring constant k_n at h = 1 (required)"}
      tangential_stiffness:
        unit: N/m
        gt: 0
        default: null
        help: >-
          hooke: tangential spring constant k_t at h = 1; default k_n 2 (1 - nu) / (2 - nu),
          Mindlin's ratio for elastic spheres (0.82 at nu = 0.3)
      restitution: {unit: "1", gt: 0, le: 1}
      friction: {unit: "1", ge: 0}
      wall_friction: {unit: "1", ge: 0, default: 0.0,
                      help: "particle-wall friction; 0 (frictionless platens) is the usual choice"}
  loading:
    keys:
      confining_stress: {unit: Pa, gt: 0, help: lateral stress held by the servo walls}
      axial_strain_rate: {unit: 1/s, gt: 0}
      max_axial_strain: {unit: "1", gt: 0, lt: 1}
      ramp_transits:
        unit: "1"
        ge: 0
        default: 30
        help: >-
          the loading plate accelerates to its speed over this many transit times of a bar
          wave in the grains across the sample height, H / sqrt(E / rho), in 20 equal steps
          of its speed (a start without impact; the packing's own wave is slower, about 6
          times at porosity 0.2: docs/results/paper/wave.md, so the default is about 5 of
          its transits); 0: the plate starts at full speed
      lateral_servo:
        choices: [proportional, pid]
        default: proportional
        help: >-
          the lateral walls' control law during loading: proportional (kp, speed limit
          sigma_c / sqrt(rho E)), or pid: speed limit 4 rate W, kp 0.5 and an integral term
          ki = c / (3 W) (c the bar wave speed), which holds sigma_c on stiff samples that
          push the walls faster than the proportional law's limit
  numerics:
    keys:
      timestep_fraction: {unit: "1", gt: 0, le: 1, default: 0.1,
                          help: "time step as a fraction of the Rayleigh time of the smallest particle (hertz) or of the collision time pi sqrt(m / (2 k_n)) of two smallest ones (hooke); the loading's, and the preparation's unless preparation.timestep_fraction says otherwise"}
  consolidation:
    help: >-
      growth and consolidation before loading; durations default to multiples of the time
      an elastic wave takes to cross the sample height, H / sqrt(E / rho)
    keys:
      growth_duration: {unit: s, gt: 0, default: null, help: "default: 20 wave transit times"}
      max_duration: {unit: s, gt: 0, default: null, help: "default: 200 wave transit times"}
      stress_tolerance: {unit: "1", gt: 0, lt: 1, default: 0.02,
                         help: relative deviation of every wall stress from the confining stress}
      kinetic_energy_tolerance:
        unit: "1"
        gt: 0
        default: 0.01
        help: >-
          kinetic energy of the load-bearing particles (>= 2 contacts) over the kinetic
          energy they would have moving at sigma_c / sqrt(rho E), the particle velocity of a
          wave that carries the confining stress through the grains (a scale of the
          confinement and the material, not of the loading: the preparation does not depend
          on the loading rate); 0.01 means an rms velocity below a tenth of it
  preparation:
    help: how the sample is brought to the state it is tested in (growth and consolidation)
    keys:
      friction:
        unit: "1"
        ge: 0
        default: null
        help: >-
          particle friction during growth and consolidation, restored to material.friction
          (and the sample consolidated again) before loading; lower makes denser samples;
          default material.friction (nothing restored)
      servo_speed_factor:
        unit: "1"
        gt: 0
        default: 1.0
        help: the stress-controlled boundaries' speed limit during preparation, over the test's
      porosity_control:
        type: bool
        default: true
        help: >-
          bring every sample to sample.porosity (on sample.porosity_basis) before loading:
          the grains grow with the plates still, the sample is consolidated, a sample looser
          than the target is densified at a lower friction under the confining stress until
          it is not, then the friction is restored; a target the material cannot hold fails
          the run with the porosity reached. false: the earlier preparation (servo plates
          during growth), the sample tested as consolidated
      porosity_tolerance:
        unit: "1"
        gt: 0
        lt: 1
        default: 0.01
        help: >-
          the band around sample.porosity every sample must be tested in, else the run fails
          (porosity control only)
      porosity_aim:
        unit: "1"
        gt: 0
        lt: 1
        default: 0.003
        help: >-
          densifying stops once the porosity is at most sample.porosity plus this
      timestep_fraction:
        unit: "1"
        gt: 0
        le: 1
        default: null
        help: >-
          the preparation's time step, as numerics.timestep_fraction (default: that one);
          set it to sweep the loading's time step on the same prepared samples
      densify_friction:
        unit: "1"
        ge: 0
        default: null
        help: >-
          the particle friction at which a sample looser than the target is densified under
          the confining stress (porosity control); default half of material.friction (a
          slow creep the control can stop near the target; at zero friction the skeleton
          collapses past it)
  output:
    help: output intervals, in axial strain during loading (the same time interval before)
    keys:
      thermo_strain_interval: {unit: "1", gt: 0, default: null, help: "default: max_axial_strain / 100"}
      dump_strain_interval: {unit: "1", gt: 0, default: null,
                             help: "contact-force dump local; default: max_axial_strain / 20"}

# Requirements across keys: `require` must hold, else `message` is the error at `key`.
checks:
  - key: material.youngs_modulus
    require: material.contact != 'hertz' or material.youngs_modulus is not None
    message: "required key is missing for contact hertz (Young's modulus E, e.g. 100 MPa)"
  - key: material.normal_stiffness
    require: material.contact != 'hooke' or material.normal_stiffness is not None
    message: "required key is missing for contact hooke (k_n in N/m at h = 1, e.g. 2e6 N/m)"
  - key: material.normal_stiffness
    require: material.contact == 'hooke' or (material.normal_stiffness is None and material.tangential_stiffness is None)
    message: "only contact hooke takes normal_stiffness and tangential_stiffness (contact is {material.contact})"
  - key: sample.radius.min
    require: sample.radius.min <= sample.radius.max
    message: "min radius {sample.radius.min:g} m is larger than max radius {sample.radius.max:g} m"
  - key: sample.radius.mean
    require: sample.radius.mean is None or sample.radius.min <= sample.radius.mean <= sample.radius.max
    message: "mean {sample.radius.mean:g} m must lie in [min, max] = [{sample.radius.min:g}, {sample.radius.max:g}] m"
  - key: sample.radius.distribution
    require: sample.radius.distribution == 'gaussian' or (sample.radius.mean is None and sample.radius.std is None)
    message: only a gaussian distribution takes mean and std
  - key: sample.radius.max
    require: 2 * sample.radius.max <= min(sample.width, sample.height)
    message: "a particle of diameter {2 * sample.radius.max:g} m does not fit in the {sample.width:g} m x {sample.height:g} m sample"
  - key: analysis.strain_window
    require: analysis.strain_window[1] <= loading.max_axial_strain
    message: "[{analysis.strain_window[0]:g}, {analysis.strain_window[1]:g}] must satisfy 0 <= start < end <= loading.max_axial_strain = {loading.max_axial_strain:g}"
  - key: output.thermo_strain_interval
    require: output.thermo_strain_interval is None or output.thermo_strain_interval <= loading.max_axial_strain
    message: "{output.thermo_strain_interval:g} must not exceed loading.max_axial_strain = {loading.max_axial_strain:g}"
  - key: output.dump_strain_interval
    require: output.dump_strain_interval is None or output.dump_strain_interval <= loading.max_axial_strain
    message: "{output.dump_strain_interval:g} must not exceed loading.max_axial_strain = {loading.max_axial_strain:g}"
  - key: output.dump_strain_interval
    require: output.dump_strain_interval is None or output.dump_strain_interval >= (output.thermo_strain_interval or loading.max_axial_strain / 100)
    message: "{output.dump_strain_interval:g} is shorter than the thermo interval {output.thermo_strain_interval or loading.max_axial_strain / 100:g}"

# ---------------------------------------------------------------- deck parameters
# quantity (from cgscale's catalogue, `cgscale scale`) or unit; level particle (tied to
# particle size or the contact model) or system (a property of the experiment); from: the
# h = 1 value, an expression over the campaign keys.
parameters:
  # ---- the sample (system level: kept in coarse_grain, scaled in exact)
  width:              {quantity: length, level: system, from: sample.width, doc: "sample width W"}
  height:             {quantity: length, level: system, from: sample.height, doc: "sample height H"}
  porosity:           {quantity: porosity, level: system, from: sample.porosity, doc: "target 2D porosity"}
  box_margin:         {unit: "1", level: system, from: 0.25,
                       doc: "box margin beyond the sample, as a fraction of W (x) or H (y)"}
  plate_overhang:     {unit: "1", level: system, from: 0.2,
                       doc: "wall plates overhang the sample by this fraction of W or H (< box_margin)"}
  # ---- the particles (particle level)
  radius_min:         {quantity: length, level: particle, from: sample.radius.min}
  radius_max:         {quantity: length, level: particle, from: sample.radius.max}
  radius_mean:        {quantity: length, level: particle, from: radius_mean(sample.radius),
                       doc: "mean of the Gaussian before truncation"}
  radius_std:         {quantity: length, level: particle, from: radius_std(sample.radius),
                       doc: "standard deviation of the Gaussian before truncation"}
  thickness:          {quantity: length, level: particle, from: 2.0 * sample.radius.max,
                       doc: "t = 2 r_max: box z extent, plate depth; stresses are force / (length x t)"}
  growth_ratio:       {unit: "1", level: particle, from: growth_ratio(sample.porosity),
                       doc: "final / initial radius of the radius growth (the packing's 1 / g)"}
  density:            {quantity: density, level: particle, from: material.density}
  youngs_modulus:     {quantity: youngs_modulus, level: particle, from: material.youngs_modulus,
                       when: material.contact == 'hertz'}
  poisson_ratio:      {quantity: poisson_ratio, level: particle, from: material.poisson_ratio,
                       when: material.contact == 'hertz'}
  restitution:        {quantity: restitution, level: particle, from: material.restitution}
  # ---- the linear contact law (hooke): its constants are quantities of their own, so each
  # rule scales them its way (k_n: h under exact, 1 under sakai_cgm and spa, h^2 under
  # dimensionless)
  normal_stiffness:   {quantity: normal_stiffness, level: particle, from: material.normal_stiffness,
                       when: material.contact == 'hooke'}
  tangential_stiffness: {quantity: tangential_stiffness, level: particle,
                       from: tangential_stiffness(material), when: material.contact == 'hooke'}
  normal_damping:     {quantity: damping_coefficient, level: particle,
                       from: "normal_damping(material, sample)", when: material.contact == 'hooke',
                       doc: "gamma_n from the restitution for two spheres of the mean radius"}
  tangential_damping: {quantity: damping_coefficient, level: particle,
                       from: "tangential_damping(material, sample)", when: material.contact == 'hooke',
                       doc: "gamma_t: the same damping ratio, gamma_n sqrt(k_t / k_n)"}
  friction:           {quantity: friction, level: particle, from: material.friction}
  wall_friction:      {quantity: friction, level: particle, from: material.wall_friction}
  # ---- numerics (particle level: tied to particle size)
  timestep:           {quantity: time_step, level: particle,
                       from: "numerics.timestep_fraction * contact_time(material, sample)",
                       doc: "numerics.timestep_fraction x the Rayleigh time of the smallest particle
                         (hertz) or the collision time of two smallest ones (hooke)"}
  preparation_timestep: {quantity: time_step, level: particle,
                       from: "(preparation.timestep_fraction or numerics.timestep_fraction) * contact_time(material, sample)",
                       doc: "the preparation's time step (growth and consolidation): preparation.timestep_fraction, default numerics.timestep_fraction, of the same contact time"}
  neighbor_skin:      {quantity: length, level: particle, from: 0.5 * sample.radius.min,
                       doc: "the preparation's neighbour skin, half the smallest radius (the radii grow
                         between the growth's neighbour-list builds)"}
  loading_neighbor_skin: {quantity: length, level: particle, from: 0.15 * sample.radius.min,
                       doc: "the loading's neighbour skin, 0.15 of the smallest radius: the quasi-static
                         loading moves the grains little, so a thinner skin lists fewer pairs
                         (6-8 % less time per step than half the radius at h = 1, docs/notes/liggghts.md)"}
  adapt_interval:     {unit: "1", level: particle, from: 10,
                       doc: "steps between radius updates during growth"}
  growth_chunks:      {unit: "1", level: particle, from: 5,
                       doc: "growth split into this many runs so neighbour lists see the radii"}
  # ---- loading (system level)
  confining_stress:   {quantity: confining_stress, level: system, from: loading.confining_stress}
  axial_strain_rate:  {quantity: strain_rate, level: system, from: loading.axial_strain_rate}
  max_axial_strain:   {quantity: strain, level: system, from: loading.max_axial_strain}
  servo_velocity:     {quantity: velocity, level: system,
                       from: "loading.confining_stress / sqrt(material.density * contact_modulus(material, sample))",
                       doc: "speed limit of the stress-controlled walls, sigma_c / sqrt(rho E)"}
  preparation_friction: {quantity: friction, level: particle,
                       from: "preparation.friction if preparation.friction is not None else material.friction",
                       doc: "particle friction of growth and consolidation (restored before loading)"}
  porosity_control:   {unit: "1", level: system, from: "1 if preparation.porosity_control else 0",
                       doc: "1: the preparation brings the sample to the target porosity (README, Porosity control)"}
  porosity_margin:    {unit: "1", level: system, from: "2.0 if sample.porosity_basis == 'bulk' else 0.0",
                       doc: "the porosity the control holds is that of the cell less this many largest diameters along every wall"}
  porosity_aim:       {unit: "1", level: system, from: preparation.porosity_aim,
                       when: preparation.porosity_control}
  porosity_band:      {unit: "1", level: system, from: preparation.porosity_tolerance,
                       when: preparation.porosity_control}
  settle_porosity:    {unit: "1", level: system, from: "settle_porosity_of(sample.porosity)",
                       doc: "porosity control: the fast growth ends at this loose porosity, the slow one at the target"}
  growth_ratio_settle: {unit: "1", level: particle,
                       from: "growth_ratio(sample.porosity) * settle_radius_ratio(sample.porosity)",
                       doc: "radius at the end of the fast growth over the packing's"}
  settle_duration:    {quantity: time, level: particle,
                       from: "settle_time(sample, material, loading) if preparation.porosity_control else 0.0",
                       doc: "the slow growth: the mean radius's last change at half the servo speed limit"}
  densify_friction:   {quantity: friction, level: particle, from: "preparation.densify_friction if preparation.densify_friction is not None else 0.5 * material.friction",
                       when: preparation.porosity_control,
                       doc: "the friction a too loose sample is densified at"}
  densify_friction_floor: {quantity: friction, level: particle, from: "0.01 * material.friction",
                       when: preparation.porosity_control,
                       doc: "the densifying friction is lowered (densify_friction_factor) when the creep stalls, down to this"}
  densify_stall_fraction: {unit: "1", level: system, from: 0.02, when: preparation.porosity_control,
                       doc: "a densifying probe makes progress when the porosity fell by this fraction of porosity_aim"}
  densify_stall_probes: {unit: "1", level: system, from: 4, when: preparation.porosity_control,
                       doc: "this many probes in a row without progress are a stall: the friction is lowered"}
  densify_friction_factor: {unit: "1", level: system, from: 0.7, when: preparation.porosity_control,
                       doc: "a stall multiplies the densifying friction by this"}
  probe_interval:     {quantity: time, level: system,
                       from: "0.25 * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "the porosity is probed at this interval while densifying"}
  preparation_servo_velocity: {quantity: velocity, level: system,
                       from: "preparation.servo_speed_factor * loading.confining_stress / sqrt(material.density * contact_modulus(material, sample))",
                       doc: "speed limit of the stress-controlled boundaries during preparation"}
  lateral_servo_velocity: {quantity: velocity, level: system,
                       from: "4.0 * loading.axial_strain_rate * sample.width",
                       when: "loading.lateral_servo == 'pid'",
                       doc: "pid: the lateral walls' speed limit in loading, 4 rate W (a wall of a sample dilating at the axial rate moves at about rate W / 2)"}
  lateral_kp:         {unit: "1", level: system, from: 0.5, when: "loading.lateral_servo == 'pid'",
                       doc: "pid: proportional gain of the lateral walls in loading"}
  lateral_ki:         {quantity: strain_rate, level: system,
                       from: "wave_speed(contact_modulus(material, sample), material.density) / (3.0 * sample.width)",
                       when: "loading.lateral_servo == 'pid'",
                       doc: "pid: integral gain, c / (3 W): the integral acts over three wave transits of the width"}
  servo_gain:         {unit: "1", level: system, from: 5,
                       doc: "proportional gain kp of the stress-controlled walls (loading)"}
  preparation_servo_gain: {unit: "1", level: system,
                       from: "5.0 * min(1.0, 0.2 / (preparation.timestep_fraction or numerics.timestep_fraction) * (5.0 / preparation.servo_speed_factor))",
                       doc: "kp of the stress-controlled walls in the preparation: 5, lowered so that a
                         wall's correction per step, kp vel_max dt (vel_max = servo_speed_factor x
                         sigma_c / sqrt(rho E), dt = fraction x contact time), never exceeds the one
                         measured stable, kp 5 at servo_speed_factor 5 and 0.2 of the contact time (at
                         0.3 with kp 5 one h = 4 sample's wall went into a limit cycle and two samples
                         were left half as stiff: docs/notes/liggghts.md); 3.33 at 5 and 0.3"}
  loading_gain:       {unit: "1", level: system, from: 10,
                       doc: "kp of the top wall while loading (it saturates at the loading velocity)"}
  unreachable_factor: {unit: "1", level: system, from: 1000,
                       doc: "the top wall's target while loading, over sigma_c W t (never reached)"}
  # ---- phases and output (system level)
  growth_duration:    {quantity: time, level: system,
                       from: "consolidation.growth_duration or (4.0 if preparation.porosity_control else 20.0) * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "the (fast) growth: 20 wave transit times, 4 under porosity control (a slow growth follows)"}
  consolidation_max_duration: {quantity: time, level: system,
                       from: "consolidation.max_duration or 200.0 * transit_time(sample.height, contact_modulus(material, sample), material.density)"}
  check_interval:     {quantity: time, level: system,
                       from: "(1.0 if preparation.porosity_control else 2.0) * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "consolidation criteria checked at this interval: 2 wave transit times, 1 under porosity control"}
  ramp_duration:      {quantity: time, level: system,
                       from: "loading.ramp_transits * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "the loading plate's speed rises to rate x H over this time, in ramp_stages equal steps"}
  ramp_stages:        {unit: "1", level: system, from: 20,
                       doc: "the steps of the plate's speed in its ramp (each a twentieth of the full speed)"}
  loading_duration:   {quantity: time, level: system,
                       from: "loading.max_axial_strain / loading.axial_strain_rate + 0.5 * loading.ramp_transits * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "max_axial_strain / axial_strain_rate, and half the ramp (the strain the plate's ramp falls behind a full-speed start)"}
  preparation_thermo_interval: {quantity: time, level: system,
                       from: "0.25 * transit_time(sample.height, contact_modulus(material, sample), material.density)",
                       doc: "thermo output during growth and consolidation: a quarter of a wave transit time (not the loading's interval: the preparation does not depend on the loading)"}
  thermo_interval:    {quantity: time, level: system,
                       from: "(output.thermo_strain_interval or (1 / 100) * loading.max_axial_strain) / loading.axial_strain_rate",
                       doc: "output.thermo_strain_interval / axial_strain_rate"}
  dump_interval:      {quantity: time, level: system,
                       from: "(output.dump_strain_interval or (1 / 20) * loading.max_axial_strain) / loading.axial_strain_rate",
                       doc: "output.dump_strain_interval / axial_strain_rate"}
  stress_tolerance:   {unit: "1", level: system, from: consolidation.stress_tolerance}
  kinetic_energy_tolerance: {unit: "1", level: system, from: consolidation.kinetic_energy_tolerance}
  quiet_velocity:     {quantity: velocity, level: system,
                       from: "loading.confining_stress / sqrt(material.density * contact_modulus(material, sample))",
                       doc: "the velocity scale of the consolidation's kinetic-energy criterion, sigma_c / sqrt(rho E): the particle velocity of a wave carrying the confining stress through the grains"}

# Requirements on one run's scaled parameters, checked before it is rendered.
render_checks:
  - require: ramp_duration < max_axial_strain / axial_strain_rate
    message: >-
      the plate's ramp ({ramp_duration:.3g} s, loading.ramp_transits) must end before
      max_axial_strain is reached ({max_axial_strain / axial_strain_rate:.3g} s at full
      speed); lower loading.ramp_transits or load further
  - require: servo_velocity < loading_neighbor_skin / (2.0 * timestep)
    message: >-
      servo velocity {servo_velocity:.3g} m/s must stay below skin / (2 dt) =
      {loading_neighbor_skin / (2.0 * timestep):.3g} m/s of the loading (LIGGGHTS refuses it);
      lower the confining stress or the time step
  - require: preparation_servo_velocity < neighbor_skin / (2.0 * preparation_timestep)
    message: >-
      the preparation's servo velocity {preparation_servo_velocity:.3g} m/s must stay below
      skin / (2 dt) = {neighbor_skin / (2.0 * preparation_timestep):.3g} m/s of its time step
      (LIGGGHTS refuses it); lower preparation.timestep_fraction or the confining stress

# The packing of each run, made by derive.py's disc_packing (random sequential addition of
# discs in [0, width] x [0, height] at radii shrunk by the packing's g; the deck grows them
# by growth_ratio = 1 / g) from these values, the radius distribution and the packing seed;
# disc_count is its expected number of discs (expand). Values are names of parameters;
# distribution reads a campaign key. The deck's `particles` are its records: x, y, radius
# (final) and diameter (initial).
packing:
  generate: disc_packing
  count: disc_count
  values: {width: width, height: height, porosity: porosity, growth_ratio: growth_ratio}
  distribution: keys.sample.radius.distribution
  radius: {min: radius_min, max: radius_max, mean: radius_mean, std: radius_std}

# Step counts, in order, from the scaled parameters (and the counts before): thermo and
# dump intervals are whole multiples of each other, the loading a whole number of dump
# intervals, growth a whole number of chunks of adapt_interval steps.
steps:
  thermo_prep: ceil_steps(preparation_thermo_interval / preparation_timestep)
  thermo: ceil_steps(thermo_interval / timestep)
  dump: ceil_steps(dump_interval / (thermo * timestep)) * thermo
  growth_chunk: ceil_steps(growth_duration / (growth_chunks * adapt_interval * preparation_timestep)) * adapt_interval
  growth: growth_chunk * growth_chunks
  settle_chunk: ceil_steps(settle_duration / (growth_chunks * adapt_interval * preparation_timestep)) * adapt_interval
  settle: "settle_chunk * growth_chunks if settle_duration > 0 else 0"
  check: ceil_steps(check_interval / preparation_timestep)
  check_max: ceil_steps(consolidation_max_duration / (check * preparation_timestep))
  consolidation_max: check * check_max
  probe: ceil_steps(probe_interval / preparation_timestep)
  probe_max: ceil_steps(consolidation_max_duration / (probe * preparation_timestep))
  loading: ceil_steps(loading_duration / (dump * timestep)) * dump
  ramp_stage: "ceil_steps(ramp_duration / (ramp_stages * timestep)) if ramp_duration > 0 else 0"
  loading_rest: loading - ramp_stage * ramp_stages

# The run's time step, its inertial number I = rate d sqrt(rho / p) (quasi-static <= 1e-3)
# and the most steps it can take (for the ETA: growth, the longest consolidation, loading).
run:
  timestep: timestep
  inertial_number: inertial_number(axial_strain_rate, 2.0 * radius_mean, density, confining_stress)
  planned_steps: growth + settle + consolidation_max + loading

# Every thermo column of the deck and the quantity whose factor scales it (verify compares
# twin / factor against the original); plane: per unit thickness; floor: an absolute floor
# of the relative deviation for columns that are ~0 (SI at h = 1; a number or an expression
# over the h = 1 run's parameters).
thermo:
  Step: {}
  phase: {}
  Time: {quantity: time}
  eps: {quantity: strain, floor: 1.0e-9}
  s_left: {quantity: stress}
  s_right: {quantity: stress}
  s_top: {quantity: stress}
  s_bot: {quantity: stress}
  nc: {}
  fn_mean: {quantity: contact_force}
  fn_2d: {quantity: contact_force, plane: true}
  ke: {quantity: kinetic_energy}
  vrms_c: {quantity: velocity}
  Atoms: {}
  zmax: {quantity: length, floor: 1.0e-9}
  vzmax: {quantity: velocity, floor: 1.0e-9}
  rmin: {quantity: length}
  rmax: {quantity: length}
  w_s: {quantity: length}
  h_s: {quantity: length}
  conv: {}
  q: {quantity: stress, floor: confining_stress}   # a difference of stresses ~ sigma_c: its rounding is relative to sigma_c
  epsv: {quantity: strain, floor: 1.0e-9}
  phi: {quantity: porosity, floor: 1.0e-9}

# How a run's loading curve (curve.csv) is built: the thermo rows of phase `phase` from the
# step of the marker `start.marker` for `start.steps` steps (boundary rows dropped), columns
# renamed; the dump local's per-entry vector norm reduced per frame; derived columns.
curve:
  phase_column: phase
  phase: loading
  start: {marker: loading_start, step: step, steps: n_load}
  x: strain
  columns:
    strain: eps
    fn_mean: fn_mean
    fn_2d: fn_2d
    s_left: s_left
    s_right: s_right
    s_top: s_top
    s_bot: s_bot
    n_contacts: nc
    deviator_stress: q
    volumetric_strain: epsv
  dump:
    file: contacts.dump
    vector: ["c_pgl[4]", "c_pgl[5]", "c_pgl[6]"]
    mean_norm: fn_mean_exact
    count: n_contacts_exact
  derived:
    fn_2d_exact: fn_mean_exact / thickness
  order: [step, strain, fn_mean, fn_2d, s_left, s_right, s_top, s_bot, n_contacts,
          fn_mean_exact, fn_2d_exact, n_contacts_exact, deviator_stress, volumetric_strain]

# What the statistics are computed of, per run, from its curve over analysis.strain_window.
# series: name -> curve column, the first the estimator, the others cross-checks and its
# fallback when it has fewer than 3 points in the window. The first measure is the primary.
measures:
  average_contact_force:
    quantity: contact_force
    level: particle
    unit: N
    doc: >-
      gradient of the mean normal contact force between spheres against axial strain (the
      paper's measure; a 3D force of a monolayer, factor h^2 under exact). Series dump: the
      exact arithmetic mean of |f_n| over the contacts of each dump frame; thermo: the deck's
      centre-distance weighted mean (0.1-1.1 % off, a cross-check)
    gradient: {x: strain, series: {dump: fn_mean_exact, thermo: fn_mean}}
  average_contact_force_2d:
    quantity: contact_force
    level: particle
    plane: true
    unit: N/m
    doc: the same per unit thickness, as PFC2D reports it (paper Eq. 35, factor h under exact)
    gradient: {x: strain, series: {dump: fn_2d_exact, thermo: fn_2d}}
  deviator_stress:
    quantity: stress
    level: system
    unit: Pa
    doc: >-
      gradient of the deviator stress q = s_top - (s_left + s_right) / 2 against axial strain,
      a stiffness of the sample (system level: coarse graining must keep it)
    gradient: {x: strain, series: {thermo: deviator_stress}}
  volumetric_strain:
    quantity: strain
    level: system
    unit: "1"
    doc: >-
      gradient of the volumetric strain 1 - A / A0 (compression positive) against axial
      strain: the dilatancy of the sample (system level)
    gradient: {x: strain, series: {thermo: volumetric_strain}}

# The state a sample is tested in, recorded at the start of loading (state.json per run,
# the state columns of samples.csv, state.md): porosities of the cell the marker's fields give
# and of its bulk (the cell less bulk_margin largest diameters along every wall), coordination
# and overlaps from the contact dump at that step, the wall stresses over the confining stress
# and the kinetic-energy criterion from the thermo row there, and the steps per phase.
state:
  marker: loading_start
  particles: particles_start.dump
  cell: {xlo: xlo, xhi: xhi, ylo: ylo, yhi: yhi}
  # the porosities: derive.py's disc_porosity (exact disc areas in the cell and its bulk)
  porosity: disc_porosity
  walls: [xlo, xhi, ylo, yhi]
  bulk_margin: 2
  contacts: {file: contacts.dump, id1: "c_pgl[1]", id2: "c_pgl[2]", overlap: "c_pgl[7]"}
  stresses: {s_left: confining_stress, s_right: confining_stress, s_top: confining_stress,
             s_bot: confining_stress}
  values: {kinetic_energy_ratio: "(vrms_c / quiet_velocity) ** 2"}
  # values of the analysis window, per run (columns of samples.csv, rows of state.md):
  # expressions over the run's parameters, its measures' values over the window (by name)
  # and window_start / window_end. The transit time of the packing's wave across the
  # sample, from its own stiffness: c = sqrt(M / rho_b), M the deviator stress's gradient
  # (a bar modulus at constant lateral stress, so a lower bound of the wave's speed and an
  # upper bound of the transit time), rho_b = rho (1 - target porosity); and how many
  # transits the window spans in time (the plate's ramp counted: the strain eps is reached
  # at eps / rate + ramp / 2 after the ramp, at sqrt(2 eps ramp / rate) during it).
  window_values:
    transit_time_s: "height / sqrt(deviator_stress / (density * (1 - porosity)))"
    window_transits: >-
      (((window_end / axial_strain_rate + 0.5 * ramp_duration
         if window_end >= 0.5 * axial_strain_rate * ramp_duration
         else sqrt(2 * window_end * ramp_duration / axial_strain_rate))
        - (window_start / axial_strain_rate + 0.5 * ramp_duration
           if window_start >= 0.5 * axial_strain_rate * ramp_duration
           else sqrt(2 * window_start * ramp_duration / axial_strain_rate)))
       / transit_time_s)
  steps:
    growth: growth_done.step
    consolidation: consolidation_done.step - growth_done.step
    preparation: loading_start.step
    loading: loading_done.step - loading_start.step
  basis: keys.sample.porosity_basis

# cgscale verify: thermo rows of this phase up to the horizon are compared step by step;
# the measure is compared statistically over seeds.
verify:
  phase: growth
  measure: average_contact_force
