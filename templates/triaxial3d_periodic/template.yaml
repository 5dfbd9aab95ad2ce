# The triaxial test in 3D (issue 22 item 4): polydisperse spheres in a cell periodic in x, y
# and z, no walls. LIGGGHTS inserts the spheres at a low solid fraction (insert/pack, inside
# the cell less a largest radius along every side, so no two overlap across a periodic
# side); the cell is compressed isotropically by a stress servo on its three lengths (fix
# deform) to the confining stress, with the porosity control of biaxial2d (a sample too
# loose is densified at a lower friction, then the friction restored); then the axial (y)
# length shortens at the constant strain rate while x and z are servo-held at sigma_c.
#
# It extends biaxial2d_periodic (and so biaxial2d): the same campaign keys, preparation
# keys, servo laws, ramp, output intervals and step plan, with what 3D changes: the cell's
# depth (sample.depth), no growth (the insertion's solid fraction, then the compression),
# the stresses over the cell volume Lx Ly Lz, a third lateral stress (s_front, z), the
# deviator q = s_yy - (s_xx + s_zz) / 2, and the triaxial measures (E50, peak deviator
# stress, peak friction angle, dilatancy) beside the average contact force's gradient.
# Stresses: pair virial over Lx Ly Lz, compression positive; s_left = s_right = s_xx and
# s_front = s_zz the lateral ones, s_top = s_bot = s_yy the axial one.
extends: biaxial2d_periodic
description: >-
  Triaxial compression of polydisperse spheres (Hertz contacts with tangential history) in
  a cell periodic in x, y and z: insertion at a low solid fraction, isotropic compression to
  the confining stress by a stress-controlled cell (fix deform on three axes) with porosity
  control, then axial loading at a constant strain rate with both lateral stresses held.
deck: in.triaxial3d_periodic
completion: {marker: loading_done, failure: run_failed}
outputs: [contacts.dump, particles_start.dump, particles_end.dump]
phases: {growth: null, insertion: 1, consolidation: 2, loading: 3}

keys:
  sample:
    keys:
      width: {help: "cell length W along x (lateral) at the start of consolidation"}
      height: {help: "cell length H along y (axial) at the start of consolidation"}
      depth: {unit: m, gt: 0, default: null, help: "cell length D along z (lateral); default W"}
      porosity: {help: "target porosity of the cell (3D: 1 - sphere volume / cell volume)"}
      porosity_basis:
        choices: [global]
        default: global
        help: "the periodic cell has no walls: its porosity is the whole cell's"
      radius:
        keys:
          distribution:
            choices: [uniform]
            default: uniform
            help: "uniform in number between min and max (LIGGGHTS' insertion draws them)"
      insertion_fraction:
        unit: "1"
        gt: 0
        le: 0.4
        default: 0.3
        help: >-
          solid fraction of the cell LIGGGHTS inserts the spheres at (random, without
          overlap), before the isotropic compression
  material:
    keys:
      contact:
        choices: [hertz]
        default: hertz
        help: "Hertz-Mindlin with tangential history (the linear law is biaxial2d's)"
  loading:
    keys:
      confining_stress: {help: "the stress held on the cell's lateral (x and z) sides"}
      ramp_transits:
        help: >-
          the axial length's rate rises to its value over this many transit times of a bar
          wave in the grains across H, H / sqrt(E / rho), in 20 equal steps (a start without
          impact); 0: at once
  consolidation:
    keys:
      growth_duration: null
      max_duration:
        help: >-
          default: the isotropic compression at the servo's speed limit, then 400 wave
          transit times across the largest side
      stress_tolerance: {help: "relative deviation of every cell stress from the confining stress"}
  preparation:
    keys:
      friction:
        help: >-
          particle friction during the isotropic compression and consolidation, restored to
          material.friction (and the sample consolidated again) before loading; lower makes
          denser samples; default material.friction (nothing restored)
      porosity_control:
        help: >-
          bring every sample to sample.porosity before loading: compressed and consolidated
          at preparation.friction, a sample looser than the target is densified at a lower
          friction under the confining stress until it is not, then the friction is
          restored; a target the material cannot hold fails the run with the porosity
          reached. false: the sample tested as consolidated

checks:
  - key: sample.radius.max
    require: 6 * sample.radius.max <= min(sample.width, sample.height, sample.depth or sample.width)
    message: >-
      a cell of {sample.width:g} x {sample.height:g} x {(sample.depth or sample.width):g} m is
      less than 3 largest diameters ({2 * sample.radius.max:g} m) along a side

parameters:
  # ---- the cell (system level) and what 3D changes
  depth:              {quantity: length, level: system, from: "sample.depth or sample.width",
                       doc: "cell length D along z"}
  porosity:           {doc: "target porosity of the cell, 1 - sphere volume / (W H D)"}
  insertion_fraction: {unit: "1", level: system, from: sample.insertion_fraction,
                       doc: "solid fraction LIGGGHTS inserts the spheres at"}
  radius_classes:     {unit: "1", level: particle, from: 5,
                       doc: "the radii: this many classes of equal number, evenly spaced from radius_min to radius_max (LIGGGHTS 3.8 inserts constant radii only)"}
  thickness: null
  radius_mean: {doc: "mean radius (uniform: (min + max) / 2)"}
  radius_std: {doc: "standard deviation of the radius (uniform: (max - min) / sqrt(12))"}
  # ---- no growth: the insertion is at the final radii
  growth_ratio: null
  growth_ratio_settle: null
  settle_porosity: null
  settle_duration: null
  adapt_interval: null
  growth_chunks: null
  growth_duration: null
  # ---- the cell's speed limit, servo and transit time across the largest side
  porosity_margin: null
  probe_interval:     {from: "0.25 * transit_time(max(sample.width, sample.height, sample.depth or sample.width), contact_modulus(material, sample), material.density)"}
  consolidation_max_duration: {from: "consolidation.max_duration or 400.0 * transit_time(max(sample.width, sample.height, sample.depth or sample.width), contact_modulus(material, sample), material.density) + compression_time(sample, material, loading, preparation)",
                       doc: "the compression from the insertion's solid fraction at the servo's speed limit, then 400 wave transit times across the largest side"}
  check_interval:     {from: "2.0 * transit_time(max(sample.width, sample.height, sample.depth or sample.width), contact_modulus(material, sample), material.density)",
                       doc: "consolidation criteria checked every 2 wave transit times across the largest side"}
  preparation_thermo_interval: {from: "0.5 * transit_time(max(sample.width, sample.height, sample.depth or sample.width), contact_modulus(material, sample), material.density)"}
  lateral_servo_velocity: {from: "4.0 * loading.axial_strain_rate * max(sample.width, sample.depth or sample.width)"}
  lateral_ki: {from: "wave_speed(contact_modulus(material, sample), material.density) / (3.0 * max(sample.width, sample.depth or sample.width))"}

steps:
  growth_chunk: null
  growth: null
  settle_chunk: null
  settle: null

run:
  planned_steps: consolidation_max + loading
  # the insertion's count: its solid fraction of the region inside the cell less a largest
  # radius along every side, over the mean sphere volume of the radius classes
  particles: insertion_fraction * (width - 2 * radius_max) * (height - 2 * radius_max) * (depth - 2 * radius_max) / mean_class_volume(radius_min, radius_max, radius_classes)

thermo:
  fn_2d: null
  zmax: null
  vzmax: null
  s_front: {quantity: stress}
  d_s: {quantity: length}
  phi_m: {quantity: angle, floor: 1.0e-6}

curve:
  columns:
    fn_2d: null
    s_front: s_front
    friction_angle: phi_m
  derived:
    fn_2d_exact: null
    dilation: -volumetric_strain
  order: [step, strain, fn_mean, s_left, s_right, s_top, s_bot, s_front, n_contacts,
          fn_mean_exact, n_contacts_exact, deviator_stress, volumetric_strain, dilation,
          friction_angle]

measures:
  average_contact_force:
    doc: >-
      gradient of the mean normal contact force between spheres against axial strain over
      the analysis window (a force: factor h^2 under exact). Series dump: the exact
      arithmetic mean of |f_n| over the contacts of each dump frame; thermo: the deck's
      centre-distance weighted mean (a cross-check)
  average_contact_force_2d: null
  deviator_stress:
    doc: >-
      gradient of the deviator stress q = s_yy - (s_xx + s_zz) / 2 against axial strain over
      the analysis window, a stiffness of the sample (system level)
  volumetric_strain:
    doc: >-
      gradient of the volumetric strain 1 - V / V0 (compression positive) against axial
      strain over the analysis window: the initial contraction (system level)
  e50:
    quantity: stress
    level: system
    unit: Pa
    doc: >-
      the secant modulus E50: the deviator stress's rise over the axial strain at which it
      first reaches half its peak (over the whole loading)
    secant: {x: strain, fraction: 0.5, window: [0.0, 1.0], series: {thermo: deviator_stress}}
  peak_deviator_stress:
    quantity: stress
    level: system
    unit: Pa
    doc: the largest deviator stress of the loading (the peak strength at sigma_c)
    peak: {x: strain, window: [0.0, 1.0], series: {thermo: deviator_stress}}
  dilatancy_rate:
    quantity: strain
    level: system
    unit: "1"
    doc: >-
      the dilatancy rate -d(eps_v)/d(eps_a), the gradient of the dilation (minus the
      volumetric strain) against axial strain over 2-4 % of axial strain, past the peak of
      these dense samples (positive: the sample dilates)
    gradient: {x: strain, window: [0.02, 0.04], series: {thermo: dilation}}
  peak_friction_angle:
    quantity: angle
    level: system
    unit: "1"
    doc: >-
      the peak mobilised friction angle, asin((s1 - s3) / (s1 + s3)) in degrees, s1 the
      axial and s3 the mean lateral stress
    peak: {x: strain, window: [0.0, 1.0], series: {thermo: friction_angle}}

# LIGGGHTS inserts the spheres: no packing of cgscale's
packing: null

state:
  cell: {xlo: xlo, xhi: xhi, ylo: ylo, yhi: yhi, zlo: zlo, zhi: zhi}
  stresses: {s_front: confining_stress}
  walls: []
  porosity: periodic_cell_porosity
  steps:
    growth: null
    insertion: insertion_done.step
    consolidation: consolidation_done.step - insertion_done.step
  window_values:
    # the transit of the packing's wave across the axial length, from its own stiffness (as
    # biaxial2d: c = sqrt(M / rho_b), M the deviator stress's gradient over the window)
    transit_time_s: "height / sqrt(max(deviator_stress, 1e-30) / (density * (1 - porosity)))"

verify:
  phase: consolidation
