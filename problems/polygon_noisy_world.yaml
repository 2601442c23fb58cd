# The pentagon task of polygon_positioning.yaml in the world of paper_noisy_world.yaml, for
# `taptraj experiment positioning`: the plant's per-tap scatter is twice the calibrated default,
# the pressure-distribution model error and the camera as there. The planners see only the problem
# blocks (`taptraj solve` refuses plant: and camera:). SI units.
object:
  shape: polygon
  vertices: [[0.036, 0.002], [0.010, 0.031], [-0.027, 0.022], [-0.031, -0.016], [0.006, -0.030]]  # m
  com: [0.004, -0.003]   # m, from the area centroid, body frame
  mass: 0.2         # kg
  support: {kind: uniform, resolution: 4}  # 240 weighted points (8: 960, four times the cost of every slide and NLP iteration)
surface:
  mu: 0.3
striker:
  mass: .inf
  mu: 0.4
  restitution: 0.3
  shape: flat
  face_width: 0.02  # m
  speed: {min: 0.01, max: 3.0}
  standoff: 0.02
start: [0.0, 0.0, 0deg]
goal: [0.020, -0.005, -45deg]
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
