name: slot_sliver_unicycle
description: "A unicycle in a 0.81 m slot (random_scene(narrow, unicycle, 1209)): at rho = 0.15, the largest clearance with an initial reference, the free channel of F^rho is under 2 mm wide; the guiding field crosses it, so the path stops after millimetres and the robot turns and creeps in the slot for the whole run."
dt: 0.2
duration: 35
goal: [2.871, -7.414]
robot:
  model: unicycle
  radius: 0.25
  v: [0, 1.5]
  omega: [-1.5, 1.5]
  state: [-0.376, -0.544, -0.224]
bounds:
- [-5.686, -8.863]
- [8.011, 1.666]
controller: {}
obstacles:
- polygon:
  - [-1.05, 0.094]
  - [0.601, -0.431]
  - [0.783, 0.14]
  - [-0.868, 0.666]
  name: slot_left
- polygon:
  - [-1.477, -1.247]
  - [0.174, -1.772]
  - [0.356, -1.201]
  - [-1.295, -0.675]
  name: slot_right
- polygon:
  - [-4.558, -5.909]
  - [-0.06, -3.783]
  - [-0.188, -3.512]
  - [-4.686, -5.637]
  name: wall0_0
- polygon:
  - [1.274, -3.152]
  - [3.125, -2.278]
  - [2.996, -2.006]
  - [1.146, -2.881]
  name: wall0_1
- polygon:
  - [4.122, -1.806]
  - [7.011, -0.441]
  - [6.883, -0.169]
  - [3.993, -1.535]
  name: wall0_2
- polygon:
  - [-3.675, -7.863]
  - [2.088, -5.139]
  - [1.96, -4.868]
  - [-3.803, -7.592]
  name: wall1_0
- polygon:
  - [2.726, -4.838]
  - [7.003, -2.816]
  - [6.875, -2.545]
  - [2.598, -4.567]
  name: wall1_1
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: unicycle
  seed: 1209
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
  shortest_path_length: 7.97595
  obstacles: 7
  narrowest_gap: 0.705
