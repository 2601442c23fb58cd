# A long task: the disk of paper_positioning.yaml moved 40 mm along x and 10 mm sideways while
# turning 60 degrees, to within 1 mm and 1 degree. One tap turns it at most 0.33 degrees per mm,
# so the rotation alone needs 180 mm of tapping: many taps, planned by the multi-tap chain of
# cones (§3.2.3). SI units.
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
start: [0.0, 0.0, 0deg]
goal: [0.040, 0.010, 60deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 12
error_model: {translation: 0.07, rotation: 0.20, lateral: 0.02, confidence: 2.0}
planner: {kind: multitap}
