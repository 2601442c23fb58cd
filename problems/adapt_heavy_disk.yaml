# A world written after the loop was (never tuned on): a larger, heavier disk (160 mm, 0.5 kg) on
# a table more slippery than the planner believes (support_friction: the world's mu is 0.75 of the
# planner's 0.25, so every slide runs 1 / 0.75 = 1.33 times as far). Run with
# `taptraj experiment adapt problems/adapt_heavy_disk.yaml`. SI units.
object:
  shape: disk
  radius: 0.08      # m
  mass: 0.5         # kg
  height: 0.02      # m
surface:
  mu: 0.25
striker:
  mass: 0.1         # kg
  mu: 0.155
  restitution: 0.5
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.015, 0.0, 8deg]         # each goal of a trial moves the disk 15 mm and turns it 8 degrees more
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8                      # per goal
planner: {kind: exact}
plant:
  effects: [{name: support_friction, values: {mu_ratio: 0.75}}]   # the world's table
  scatter: {mu: 0.01, torque_scale: 0.02, striker_mu: 0.03, restitution: 0.01,
            device_position: 0.0001, device_heading: 0.1deg}
