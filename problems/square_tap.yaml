# The square block of square_block.yaml struck with a flat-faced striker. A flat face meets a
# square at a corner (normal = the heading) or, struck near one end of the face, like a point
# on an edge; flush with an edge the impulse acts at the middle of the overlap. SI units.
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
  resolution: {position: 0.015, heading: 10deg}
