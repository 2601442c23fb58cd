# A uniform square block: nonaxisymmetric, so it drifts sideways a little as it slides.
object:
  shape: square
  side: 0.06        # m
  mass: 0.2         # kg
surface:
  mu: 0.3
