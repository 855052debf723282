name: bicycle_slot_keep
description: 'A car across a slot (random_scene(narrow, bicycle, 713)): 12 cm wider than the car after the dilation, the car 1.8 rad off the slot''s axis and 3.7 cm from either wall. The drive-out''s legs kept (1 - f) rho0 = 3 cm from the walls: one step of 5 cm a leg and a 1.2 s steering swap after each, 0.07 rad per 1.4 s; the car left the slot after 30 s and timed out 2 m from the goal.'
dt: 0.2
duration: 45
goal: [10.702, 2.401]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-0.276, -0.03, 1.024, 0.0]
bounds:
- [-2.719, -3.98]
- [11.702, 7.72]
controller: {}
obstacles:
- polygon:
  - [-0.867, 0.978]
  - [0.791, -0.631]
  - [1.209, -0.2]
  - [-0.449, 1.408]
  name: slot_left
- polygon:
  - [-1.719, 0.099]
  - [-0.061, -1.509]
  - [0.357, -1.078]
  - [-1.301, 0.53]
  name: slot_right
- polygon:
  - [9.344, -2.915]
  - [8.655, 0.197]
  - [8.362, 0.132]
  - [9.051, -2.98]
  name: wall0_0
- polygon:
  - [8.37, 1.481]
  - [7.21, 6.72]
  - [6.917, 6.655]
  - [8.077, 1.417]
  name: wall0_1
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: bicycle
  seed: 713
  knobs:
    gap: [1.2, 3.0]
    slot_length: [1.5, 3.0]
    n_walls: [1, 3]
    wall_length: [8.0, 14.0]
    distance: [7.0, 12.0]
    margin: 0.03
    heading_noise: 3.141592653589793
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 11.862354
  obstacles: 4
  narrowest_gap: 0.624
