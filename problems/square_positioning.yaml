# A nonaxisymmetric object: the square block of square_tap.yaml (flat-faced striker), moved 15 mm
# along x and 5 mm along y while turning 60 degrees, to within 1 mm and 1 degree. SI units.
# It drifts sideways as it slides; the next tap, re-aimed from where it really is, takes the drift
# out. Every planner but robust_nlp plans it in (x, y, theta) (taptraj/planners/polygon.py,
# polygon_chain.py).
object:
  shape: square
  side: 0.06        # m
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
