# The paper's positioning task (paper_positioning.yaml) in a noisier world, for
# `taptraj experiment`: the plant's per-tap scatter is twice the calibrated default (which
# reproduces the paper's single-tap accuracy, §2.3), everything else as there. The planners see
# only the problem blocks; plant: and camera: are the simulated world's (an experiment file:
# `taptraj solve` refuses these two blocks). SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
  torque_scale: 2.17
striker:
  mass: 0.1         # kg
  mu: 0.155         # striker-disk friction: a third of the task's rotation per 10 mm tap
  restitution: 0.5
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8
error_model:        # one tap's execution error, 1-sigma (§2.3: 5-10 % in translation, 10-25 % in rotation)
  translation: 0.07
  rotation: 0.20
  lateral: 0.0
  confidence: 2.0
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
