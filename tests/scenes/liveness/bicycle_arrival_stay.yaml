name: bicycle_arrival_stay
description: 'Car arrival, staying: the car enters the goal tolerance at 4-5 cm with 0.18 m/s
  left; the MPC carried it on to 5.3 cm and back (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'',
  19) from t = 26.6 s)'
dt: 0.2
duration: 6
goal: [-10.745, -1.774]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-9.605, -2.13, 3.017, -0.267]
bounds:
- [-11.76, -8.216]
- [1.937, 5.383]
controller: {}
obstacles:
- polygon:
  - [-0.303, -0.381]
  - [-0.597, 1.563]
  - [-1.19, 1.473]
  - [-0.897, -0.47]
  name: slot_left
- polygon:
  - [0.937, -0.193]
  - [0.643, 1.75]
  - [0.05, 1.661]
  - [0.343, -0.283]
  name: slot_right
- polygon:
  - [-10.76, 3.879]
  - [-9.422, -1.513]
  - [-9.131, -1.441]
  - [-10.469, 3.951]
  name: wall0_0
- polygon:
  - [-9.145, -2.631]
  - [-8.203, -6.428]
  - [-7.912, -6.356]
  - [-8.854, -2.559]
  name: wall0_1
- polygon:
  - [-7.408, 4.311]
  - [-6.072, -1.073]
  - [-5.781, -1]
  - [-7.117, 4.383]
  name: wall1_0
- polygon:
  - [-5.909, -1.733]
  - [-4.549, -7.216]
  - [-4.257, -7.144]
  - [-5.617, -1.661]
  name: wall1_1
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: bicycle
  seed: 19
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
  shortest_path_length: 12.146382
  obstacles: 6
  narrowest_gap: 0.654
