# The paper's positioning task (§3.3): an aluminium disk on formica is to move 10 mm and turn
# 10 degrees, to within 1 mm and 1 degree. SI units. `taptraj solve` plans it; the README's first
# command.
#
# How the striker was chosen. The paper's task is "about three times as much rotation as can be
# achieved in a single 10 mm tap". With the paper's measured torque scale 2.17 (§2.3: the real
# disks met more frictional torque than the uniform-pressure model predicts) and a smooth steel
# striker of friction 0.155 on the disk (solved for: a third of 10 degrees per 10 mm), one 10 mm
# tap turns the disk at most 3.34 degrees (check: `taptraj cone problems/paper_positioning.yaml`
# prints the cone's half-width, 5.822 rad/m = 0.3336 deg per mm). The shipped disk_tap.yaml
# (striker mu 0.3, torque scale 1) gives 8.4 degrees per 10 mm instead.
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
  mu: 0.155         # striker-disk friction: a third of the task's rotation per 10 mm tap
  restitution: 0.5
  shape: point
  speed: {min: 0.01, max: 3.0}   # m/s
  standoff: 0.02    # m
start: [0.0, 0.0, 0deg]
goal: [0.010, 0.0, 10deg]
tolerance: {position: 0.001, heading: 1deg}
max_taps: 8
error_model:        # one tap's execution error, 1-sigma (§2.3: 5-10 % in translation, 10-25 % in rotation)
  translation: 0.07
  rotation: 0.20
  lateral: 0.0
  confidence: 2.0
planner: {kind: exact}
