name: slot_sliver_omni
description: "An omnidirectional robot in a 0.807 m slot (random_scene(narrow, omnidirectional, 55)): at rho = 0.15, the largest clearance with an initial reference, the free channel of F^rho is 1.3 mm wide; the guiding field crosses it, so the path stops after millimetres and the robot creeps for the whole run."
dt: 0.2
duration: 45
goal: [10.612, -2.694]
robot:
  model: omnidirectional
  radius: 0.25
  vmax: 1
  state: [0.665, 0.741]
bounds:
- [-1.596, -8.794]
- [12.526, 5.488]
controller:
  R: [10, 10]
obstacles:
- polygon:
  - [-0.008, -0.555]
  - [0.435, 1.64]
  - [-0.154, 1.759]
  - [-0.596, -0.436]
  name: slot_left
- polygon:
  - [1.372, -0.833]
  - [1.814, 1.362]
  - [1.226, 1.481]
  - [0.784, -0.714]
  name: slot_right
- polygon:
  - [3.712, -7.422]
  - [5.348, -2.683]
  - [5.065, -2.585]
  - [3.428, -7.324]
  name: wall0_0
- polygon:
  - [5.644, -1.827]
  - [7.502, 3.554]
  - [7.219, 3.652]
  - [5.361, -1.729]
  name: wall0_1
- polygon:
  - [7.762, -7.794]
  - [8.102, -6.808]
  - [7.819, -6.71]
  - [7.478, -7.696]
  name: wall1_0
- polygon:
  - [8.452, -5.796]
  - [9.42, -2.993]
  - [9.136, -2.895]
  - [8.168, -5.698]
  name: wall1_1
- polygon:
  - [9.724, -2.111]
  - [11.526, 3.107]
  - [11.243, 3.205]
  - [9.441, -2.013]
  name: wall1_2
- polygon:
  - [2.503, -4.914]
  - [3.552, -1.876]
  - [3.269, -1.778]
  - [2.22, -4.816]
  name: wall2_0
- polygon:
  - [3.919, -0.814]
  - [4.669, 1.357]
  - [4.385, 1.455]
  - [3.636, -0.716]
  name: wall2_1
- polygon:
  - [4.956, 2.188]
  - [5.716, 4.39]
  - [5.433, 4.488]
  - [4.672, 2.286]
  name: wall2_2
meta:
  generator: tunnelqp.scenes
  family: narrow
  robot: omnidirectional
  seed: 55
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
  shortest_path_length: 11.849302
  obstacles: 10
  narrowest_gap: 0.807
