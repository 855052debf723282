name: bicycle_arrival_arc
description: 'Car arrival: the MPC brought the car into its last metre at 1.3 m/s along a field
  path that passes the goal; it ended 0.28 m beside the goal, inside its turning circle, and a
  multi-point turn drove it 0.45 m away and back (overshoot 0.446 m). (tunnelqp.scenes.random_scene(''clutter'',
  ''bicycle'', 6))'
dt: 0.2
duration: 35
goal: [-5.535, 5.733]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.076, -0.313, 3.085, 0]
bounds:
- [-6.535, -4.603]
- [1.076, 8.115]
controller: {}
obstacles:
- polygon:
  - [-4.366, 4.751]
  - [-3.292, 3.277]
  - [-2.04, 4.189]
  - [-2.179, 4.379]
  - [-3.24, 3.605]
  - [-4.038, 4.7]
  - [-2.976, 5.473]
  - [-3.114, 5.663]
  reference: [-3.203, 4.47]
  name: static0
- polygon:
  - [-0.622, -1.922]
  - [-2.181, -1.218]
  - [-2.383, -1.665]
  - [-1.271, -2.167]
  - [-1.828, -3.401]
  - [-1.381, -3.603]
  reference: [-1.394, -2.248]
  name: static1
- polygon:
  - [-2.177, 4.396]
  - [-1.445, 4.977]
  - [-1.564, 5.126]
  - [-2.146, 4.664]
  - [-2.67, 5.323]
  - [-2.819, 5.204]
  reference: [-2.147, 4.859]
  name: static2
- circle:
    center: [-3.713, 6.418]
    radius: 0.696
  name: static3
- polygon:
  - [-2.57, 0.906]
  - [-0.411, 0.501]
  - [-0.013, 2.62]
  - [-0.37, 2.687]
  - [-0.701, 0.925]
  - [-2.145, 1.196]
  - [-1.815, 2.958]
  - [-2.172, 3.025]
  reference: [-1.291, 1.763]
  name: static4
- polygon:
  - [-3.297, 0.111]
  - [-2.62, -1.162]
  - [-2.359, -1.023]
  - [-2.896, -0.011]
  - [-2.245, 0.335]
  - [-2.384, 0.597]
  reference: [-2.767, -0.151]
  name: static5
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: bicycle
  seed: 6
  knobs:
    n_obstacles: [3, 20]
    size: [0.3, 1.2]
    distance: [6.0, 12.0]
    spread: 2.5
    shapes: [circle, ellipse, convex, u, l, star]
    margin: 0.1
    heading_noise: 0.7853981633974483
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 10.225006
  obstacles: 6
