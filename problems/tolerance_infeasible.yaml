# Infeasible on purpose, for the multitap planner: a goal the tolerance cannot hold. Its last tap
# must be short enough that its error ellipse (2 sigma of 7 % of its length) stays within the
# 0.1 mm tolerance, i.e. at most 0.71 mm long, but the device's slowest strike (0.2 m/s) moves the
# disk further than that, so the chain of cones has no first cone. (The exact planner, which
# ignores the error model, plans it.) Exits with code 2. SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
  torque_scale: 2.17
striker:            # as in paper_positioning.yaml
  mass: 0.1         # kg
  mu: 0.155
  restitution: 0.5
  shape: point
  speed: {min: 0.2, max: 3.0}    # m/s: the slowest strike is not slow enough
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.0001, heading: 1deg}
max_taps: 8
error_model: {translation: 0.07, rotation: 0.20, lateral: 0.0, confidence: 2.0}
planner: {kind: multitap}
