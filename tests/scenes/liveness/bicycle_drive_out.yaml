name: bicycle_drive_out
description: 'Driving out of a slot forward: a car stands in a slot 13 cm wider than itself
  (after the robot-radius dilation, rho = 0.0375), 0.19 rad off its axis, facing the way out;
  the goal lies 4 m beyond the slot end ahead of it.  The MPC drove it into the wall at the
  lock and crept there (the tunnel, 2.5 cm wide, admits no turn), the multi-point turn turned
  it to face the chord and handed back, and it never left; driving out along the path it
  leaves the slot and turns where it has room (docs/design/liveness.md, mechanism 24; the
  pattern of random_scene(''narrow'', ''bicycle'', 686) and about forty other c6000 misses).'
dt: 0.2
duration: 30
goal: [-5.0, 1.5]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.3, 0.03, 2.95, 0.0]
bounds:
- [-7.0, -3.0]
- [3.0, 4.0]
controller: {}
obstacles:
- polygon:
  - [-1.2, 0.315]
  - [1.2, 0.315]
  - [1.2, 0.915]
  - [-1.2, 0.915]
  name: slot_left
- polygon:
  - [-1.2, -0.915]
  - [1.2, -0.915]
  - [1.2, -0.315]
  - [-1.2, -0.315]
  name: slot_right
