# The paper's high-precision experiment (§3.4): the task of paper_positioning.yaml (10 mm and 10
# degrees to within 1 mm and 1 degree), but every device pose the planner asks for is rounded to
# the nearest 15 mm in position and 10 degrees in heading (world frame), and the next tap is
# planned from the pose the rounded command really reaches. The paper used the exact two-tap
# planner this way; its trials took 5-6 taps. SI units.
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
  mu: 0.155
  restitution: 0.5
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
  resolution: {position: 0.015, heading: 10deg}
  round_to_resolution: true
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 12
planner: {kind: exact}
