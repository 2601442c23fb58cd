# A world outside the effect catalogue: the table is tilted (table_tilt, slope 0.02 rad along x:
# gravity pulls the disk downhill with 2% of its weight), which no catalogue effect describes. The
# planner's model is the paper's (torque scale 2.17 known). The adaptive planner should see
# `unexplained` (or a catalogue effect that does not help) and do no worse than the nominal one.
# Run with `taptraj experiment adapt problems/adapt_outside.yaml`. SI units.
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
  effects: [{name: table_tilt, values: {slope_x: 0.02}}]   # outside the catalogue
  scatter: {mu: 0.01, torque_scale: 0.02, striker_mu: 0.03, restitution: 0.01,
            device_position: 0.0001, device_heading: 0.1deg}
