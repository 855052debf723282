name: bicycle_back_out
description: 'Backing out of a slot: a car stands in a slot 12 cm wider than itself (after the
  robot-radius dilation, rho = 0.0375), 0.1 rad off its axis with its rear to the way out; the
  goal lies 4 m beyond the slot end behind it.  The multi-point turn tried to turn the car round
  inside the slot (legs of a few cm) and it never left; backing out along the way, it turns
  where it has room (docs/design/liveness.md, mechanism 22; the pattern of
  random_scene(''narrow'', ''bicycle'', 11) and eight other c6000 misses).'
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
  state: [0.4, 0.0, 0.1, 0]
bounds:
- [-7.0, -3.0]
- [3.0, 4.0]
controller: {}
obstacles:
- polygon:
  - [-1.2, 0.31]
  - [1.2, 0.31]
  - [1.2, 0.91]
  - [-1.2, 0.91]
  name: slot_left
- polygon:
  - [-1.2, -0.91]
  - [1.2, -0.91]
  - [1.2, -0.31]
  - [-1.2, -0.31]
  name: slot_right
