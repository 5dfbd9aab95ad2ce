# The wall-free periodic variant of biaxial2d: the same experiment in a cell periodic in x
# and y, stress-controlled through fix deform, without mesh walls. It extends biaxial2d:
# the same campaign keys, checks, parameters, step plan, thermo columns, curve and measures
# (see ../biaxial2d/template.yaml), less the five parameters only walls use. Everything
# given here replaces or (with null) removes the entry of biaxial2d of the same name.
#
# servo_velocity keeps its meaning, the speed limit of one boundary: the cell length changes
# at most at 2 x servo_velocity (two boundaries), so the servo law is that of two opposite
# servo walls, dL/dt = 2 v_max clamp(kp (sigma - sigma_c) / sigma_c, -1, 1). Stresses are
# the pair virial over the cell volume Lx Ly t (compression positive); s_left = s_right is
# the lateral (xx) stress, s_top = s_bot the axial (yy) one, w_s and h_s the cell lengths.
extends: biaxial2d
description: >-
  Biaxial compression of a monolayer of spheres centred in the plane z = 0
  (2D-restricted, Hertz contacts with tangential history) in a cell periodic in x and y:
  radius growth in the fixed cell W x H, consolidation to the confining stress by a
  stress-controlled cell (fix deform, proportional servo on the pair-virial stress), then
  axial loading at a constant strain rate with the lateral stress servo-controlled.
deck: in.biaxial2d_periodic
# one deck, preparation and loading together (not yet split as biaxial2d is)
prepare: null

keys:
  material:
    keys:
      wall_friction:
        help: accepted for campaigns shared with biaxial2d; without walls it has no effect
  loading:
    keys:
      lateral_servo:
        help: >-
          the cell's lateral length in loading: proportional (speed limit sigma_c / sqrt(rho
          E) per boundary) or pid (the walls' PID law of biaxial2d for the cell length:
          speed limit 4 rate W per boundary, kp 0.5, ki c / (3 W))

parameters:
  box_margin: null
  plate_overhang: null
  wall_friction: null
  loading_gain: null
  unreachable_factor: null
  thickness: {doc: "t = 2 r_max: box z extent; stresses are pair virial / (Lx Ly t)"}
  servo_velocity: {doc: "speed limit of one cell boundary, sigma_c / sqrt(rho E): |dL/dt| <= 2 servo_velocity"}
  servo_gain: {doc: "proportional gain kp of the stress-controlled cell lengths"}

# No walls: the bulk is the whole cell, and discs across its sides count with their images.
state:
  walls: []
