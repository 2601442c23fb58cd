# An impact the planner gets wrong: the striker bounces off the disk with Poisson's restitution
# 0.8, where the planner's model says 0.5 (striker.restitution), so every tap sends the disk
# (1.8 / 1.5)^2 = 1.44 times as far as planned. The rest is the paper's positioning task
# (paper_positioning.yaml, its torque scale 2.17 known). Run with
# `taptraj experiment adapt problems/adapt_impact.yaml`. SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
  torque_scale: 2.17
striker:
  mass: 0.1         # kg
  mu: 0.155
  restitution: 0.5  # the planner's belief
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]        # each goal of a trial moves the disk 10 mm and turns it 10 degrees more
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8                      # per goal
planner: {kind: exact}
plant:
  effects: [{name: impact_restitution, values: {restitution: 0.8}}]   # the world's bounce
  scatter: {mu: 0.01, torque_scale: 0.02, striker_mu: 0.03, restitution: 0.01,
            device_position: 0.0001, device_heading: 0.1deg}
