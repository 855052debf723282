name: bicycle_back_out_aim
description: 'A car nose-in in a 0.13 m-wide slot (after the dilation, rho = 0.075), its rear to the way out: the back-out''s legs aimed the rear at the chord 3 m along while its reversing pursued the path point 1 m along, and the two undid each other (one step forward at the lock, one back) for 7 s. (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'', 566), code 74e8273)'
dt: 0.2
duration: 40
goal: [-6.56, -3.131]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.945, 0.63, 0.747, 0]
bounds:
- [-8.304, -8.717]
- [3.295, 4.852]
controller: {}
obstacles:
- polygon:
  - [0.064, -0.293]
  - [1.08, 1.751]
  - [0.543, 2.018]
  - [-0.473, -0.026]
  name: slot_left
- polygon:
  - [1.279, -0.896]
  - [2.295, 1.148]
  - [1.757, 1.415]
  - [0.741, -0.63]
  name: slot_right
- polygon:
  - [-7.304, 3.717]
  - [-4.837, -1.205]
  - [-4.569, -1.071]
  - [-7.036, 3.852]
  name: wall0_0
- polygon:
  - [-4.261, -2.356]
  - [-2.371, -6.126]
  - [-2.103, -5.992]
  - [-3.992, -2.221]
  name: wall0_1
- polygon:
  - [-1.961, -6.946]
  - [-1.574, -7.717]
  - [-1.305, -7.583]
  - [-1.692, -6.811]
  name: wall0_2
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: bicycle
  seed: 566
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
  shortest_path_length: 8.622486
  obstacles: 5
  narrowest_gap: 0.756
