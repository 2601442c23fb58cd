# The aluminium disk of aluminium_disk.yaml with a tapping device (paper §2.2, §3.4).
# A round-nosed steel striker: every contact normal of a disk passes through its centre, so
# spin comes only from friction: R omega0 / |v0| <= 2 mu / sqrt(1 + mu^2) (= 0.575 for mu 0.3).
# SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
striker:
  mass: 0.1         # kg, the free-flying striker
  mu: 0.3           # striker-disk friction
  restitution: 0.5  # Poisson's coefficient
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m, device pose to contact along the heading
  resolution: {position: 0.015, heading: 10deg}   # paper §3.4
