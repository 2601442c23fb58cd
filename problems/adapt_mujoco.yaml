# An external world: MuJoCo's contact model (a cylinder on a plane struck by a 5 mm sphere: soft
# contacts, the cylinder touching the plane on its rim, table friction during the impact), the
# scene of `taptraj synth --engine mujoco`. The planner's model is what a user would write for the
# disk (uniform pressure, Poisson's restitution 0.5, striker friction 0.3); it never sees MuJoCo,
# only the camera. No oracle: no catalogue model is MuJoCo's truth. Run with
# `taptraj experiment adapt problems/adapt_mujoco.yaml` (needs `pip install -e '.[mujoco]'`). SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
striker:
  mass: 0.1         # kg
  mu: 0.3
  restitution: 0.5
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]        # each goal of a trial moves the disk 10 mm and turns it 10 degrees more
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8                      # per goal
planner: {kind: exact}
plant:
  engine: mujoco                 # the world: MuJoCo, not taptraj's forward model
  scatter: {mu: 0.01, device_position: 0.0001, device_heading: 0.1deg}
