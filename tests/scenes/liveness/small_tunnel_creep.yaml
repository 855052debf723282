name: small_tunnel_creep
description: "An omnidirectional robot at the start of a narrow passage (random_scene(narrow, omnidirectional, 1220)): rho is lowered to 0.0375 for it, the tunnel is 2.3 cm wide, and every QP step passes the tunnel at its stage points but leaves it between them; the certificate fails at every step and the robot stands for the whole run."
dt: 0.2
duration: 45
goal: [7.339, -6.188]
robot:
  model: omnidirectional
  radius: 0.25
  vmax: 1
  state: [0.254, 0.769]
bounds:
- [-2.371, -9.131]
- [10.762, 2.824]
controller:
  R: [10, 10]
obstacles:
- polygon:
  - [-0.92, -0.08]
  - [0.403, 1.428]
  - [-0.048, 1.824]
  - [-1.371, 0.316]
  name: slot_left
- polygon:
  - [0.016, -0.901]
  - [1.339, 0.607]
  - [0.888, 1.003]
  - [-0.435, -0.506]
  name: slot_right
- polygon:
  - [-0.094, -7.563]
  - [3.677, -3.723]
  - [3.463, -3.513]
  - [-0.308, -7.353]
  name: wall0_0
- polygon:
  - [4.65, -2.731]
  - [5.922, -1.436]
  - [5.708, -1.226]
  - [4.436, -2.521]
  name: wall0_1
- polygon:
  - [6.417, -0.932]
  - [7.25, -0.084]
  - [7.036, 0.127]
  - [6.203, -0.722]
  name: wall0_2
- polygon:
  - [1.907, -8.131]
  - [5.4, -4.575]
  - [5.186, -4.364]
  - [1.693, -7.921]
  name: wall1_0
- polygon:
  - [6.016, -3.947]
  - [7.006, -2.938]
  - [6.792, -2.728]
  - [5.802, -3.737]
  name: wall1_1
- polygon:
  - [7.794, -2.136]
  - [9.762, -0.132]
  - [9.548, 0.078]
  - [7.58, -1.926]
  name: wall1_2
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: omnidirectional
  seed: 1220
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
  shortest_path_length: 10.6989
  obstacles: 8
  narrowest_gap: 0.646
