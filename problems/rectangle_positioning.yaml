# A 2:1 rectangular block (80 mm x 40 mm, a phone or a book; flat-faced striker), moved 15 mm
# along x and 5 mm along y while turning 60 degrees, to within 1 mm and 1 degree: one tap cannot
# turn it that much over that distance, so it needs at least two. SI units. The exact and
# conservative planners plan it in (x, y, theta) over taps on its edges
# (taptraj/planners/polygon.py); the object and striker are the square's (square_positioning.yaml)
# but for the footprint.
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
