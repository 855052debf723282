name: bicycle_slot_sliver
description: 'A car in the middle of a 1.11 m slot, 0.303 m from both walls after the robot-radius dilation: at rho = 0.3 the free channel of F^rho is 6 mm wide and the field path stops after 1 cm (mechanism 17''s sliver); the car stood there for good (MPC optimal at v ~ 0) while the sliver rule was off for cars. (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'', 638), code 74e8273)'
dt: 0.2
duration: 45
goal: [-5.534, -4.969]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-0.389, 0.345, -2.284, 0]
bounds:
- [-10.679, -8.946]
- [1.994, 2.953]
controller: {}
obstacles:
- polygon:
  - [-0.07, 1.336]
  - [0.413, -0.566]
  - [0.994, -0.418]
  - [0.511, 1.484]
  name: slot_left
- polygon:
  - [-1.723, 0.916]
  - [-1.24, -0.986]
  - [-0.659, -0.838]
  - [-1.142, 1.064]
  name: slot_right
- polygon:
  - [-7.129, 1.738]
  - [-4.3, -1.002]
  - [-4.091, -0.786]
  - [-6.92, 1.953]
  name: wall0_0
- polygon:
  - [-3.578, -1.7]
  - [0.74, -5.881]
  - [0.948, -5.665]
  - [-3.37, -1.485]
  name: wall0_1
- polygon:
  - [-9.679, 0.36]
  - [-8.634, -0.652]
  - [-8.425, -0.436]
  - [-9.47, 0.576]
  name: wall1_0
- polygon:
  - [-7.764, -1.494]
  - [-4.115, -5.027]
  - [-3.906, -4.812]
  - [-7.556, -1.278]
  name: wall1_1
- polygon:
  - [-3.588, -5.537]
  - [-1.1, -7.946]
  - [-0.891, -7.73]
  - [-3.379, -5.322]
  name: wall1_2
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: bicycle
  seed: 638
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
  shortest_path_length: 10.270803
  obstacles: 7
  narrowest_gap: 0.733
