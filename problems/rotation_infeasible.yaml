# Infeasible on purpose: the paper's task (10 mm and 10 degrees) in a single tap. One tap turns
# the disk at most 0.33 degrees per mm (its reachable cone) and the task needs 1 degree per mm:
# at least two taps, and max_taps is 1. Every planner says so and exits with code 2. SI units.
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
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 1
planner: {kind: exact}
