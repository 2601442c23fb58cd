# The paper's own calibration (§2.3) done by the robot: the real disk met 2.17 times the frictional
# torque of the uniform-pressure model, a factor the paper found by hand. Here the planner does not
# know it (surface.torque_scale 1, the nominal model); the world does (plant.effects). Run with
# `taptraj experiment adapt problems/adapt_torque_scale.yaml`: the nominal planner keeps planning
# with the wrong torque, the adapted one films its taps, diagnoses them and re-plans with the
# fitted factor, the oracle plans with 2.17 from the start. SI units.
object:
  shape: disk
  radius: 0.05      # m
  mass: 0.2         # kg
  height: 0.01      # m
surface:
  mu: 0.3
  torque_scale: 1.0 # the planner's belief: the uniform-pressure model
striker:
  mass: 0.1         # kg
  mu: 0.155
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
  effects: [{name: torque_scale, values: {scale: 2.17}}]   # the world's torque, unknown to the planner
  scatter: {mu: 0.01, torque_scale: 0.02, striker_mu: 0.03, restitution: 0.01,
            device_position: 0.0001, device_heading: 0.1deg}
