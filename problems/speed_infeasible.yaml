# Infeasible on purpose: a speed range too narrow. The striker fires at 0.15 m/s at most, so one
# tap moves the disk less than a millimetre, and 8 taps (max_taps) cannot cover the 10 mm.
# Every planner says so and exits with code 2. SI units.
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
  speed: {min: 0.01, max: 0.15}  # m/s: too slow for the task
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8
planner: {kind: exact}
