# A world written after the loop was (never tuned on): a 60 mm square block struck by a heavy flat
# striker (square_positioning.yaml) that bounces less than the planner believes (Poisson's
# restitution 0.1 in the world, 0.3 in the planner: every tap sends the block (1.1 / 1.3)^2 = 0.72
# times as far as planned). Run with `taptraj experiment adapt problems/adapt_square.yaml`. SI units.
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
  restitution: 0.3  # the planner's belief
  shape: flat
  face_width: 0.02  # m
  speed: {min: 0.01, max: 3.0}
  standoff: 0.02
start: [0.0, 0.0, 0deg]
goal: [0.015, 0.005, 20deg]      # each goal of a trial moves the block 15.8 mm and turns it 20 degrees more
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8                      # per goal
planner: {kind: exact}
plant:
  effects: [{name: impact_restitution, values: {restitution: 0.1}}]   # the world's bounce
  scatter: {mu: 0.01, torque_scale: 0.02, striker_mu: 0.03, restitution: 0.01,
            device_position: 0.0001, device_heading: 0.1deg}
