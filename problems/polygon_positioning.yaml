# An irregular convex pentagon (about 65 mm across) whose centre of mass is 5 mm off its
# area centroid (a weight glued inside), struck with a flat face: moved 20 mm along x and 5 mm
# along -y while turning -45 degrees, to within 1 mm and 1 degree; one tap cannot turn it that
# much over that distance, so it needs at least two. SI units. The support is the uniform
# footprint's pressure moved to the centre of mass (a body at rest has its centre of pressure
# there); the exact and conservative planners plan it in (x, y, theta) over taps on its edges
# (taptraj/planners/polygon.py).
object:
  shape: polygon
  vertices: [[0.036, 0.002], [0.010, 0.031], [-0.027, 0.022], [-0.031, -0.016], [0.006, -0.030]]  # m
  com: [0.004, -0.003]   # m, from the area centroid, body frame
  mass: 0.2         # kg
  support: {kind: uniform, resolution: 4}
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
