# The 2:1 rectangle task of rectangle_positioning.yaml in the world of paper_noisy_world.yaml, for
# `taptraj experiment positioning`: the plant's per-tap scatter is twice the calibrated default,
# the pressure-distribution model error and the camera as there. The planners see only the problem
# blocks (`taptraj solve` refuses plant: and camera:). SI units.
object:
  shape: rectangle
  length: 0.08      # m, along body x
  width: 0.04       # m, along body y
  mass: 0.2         # kg
  support: {kind: uniform, resolution: 8}
surface:
  mu: 0.3
striker:
  mass: .inf        # a heavy striker: the impact does not slow it
  mu: 0.4
  restitution: 0.3
  shape: flat
  face_width: 0.02  # m
  speed: {min: 0.01, max: 3.0}
  standoff: 0.02
start: [0.0, 0.0, 0deg]
goal: [0.015, 0.005, 60deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8
planner: {kind: exact}
plant:
  effects: [{name: pressure_distribution, values: {rim: 0.5}}]   # the default model error
  scatter:                # per tap, 1-sigma; the defaults doubled
    mu: 0.14              # relative, log-normal
    torque_scale: 0.30    # relative, log-normal
    striker_mu: 0.40      # relative, log-normal
    restitution: 0.08     # absolute
    device_position: 0.001  # m, per world axis
    device_heading: 1deg
camera:                   # the defaults, written out
  position_noise: 0.0001  # m
  heading_noise: 0.1deg
  position_resolution: 0.00025  # m
  heading_resolution: 0.25deg
