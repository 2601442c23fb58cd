# An aluminium disk on formica, like the paper's positioning experiments (§3.3).
# SI units. Used by the README's first command and by the tests.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
