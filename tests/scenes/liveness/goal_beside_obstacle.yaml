name: goal_beside_obstacle
description: "A goal 2.5 cm outside the rho-dilated star obstacle of a large cluster (random_scene(clutter, omnidirectional, 16)): beside it the field is almost tangential and its Euler steps zigzag across the ray to the goal, 10 cm from it, for good."
dt: 0.2
duration: 45
goal: [6.852, 4.37]
robot:
  model: omnidirectional
  radius: 0.25
  vmax: 1
  state: [0.134, -0.139]
bounds:
- [-3.345, -1.564]
- [8.67, 6.823]
controller:
  R: [10, 10]
obstacles:
- circle:
    center: [5.334, 5.483]
    radius: 0.34
  name: static0
- polygon:
  - [5.638, 1.434]
  - [7.482, 1.259]
  - [7.67, 3.244]
  - [7.307, 3.279]
  - [7.153, 1.657]
  - [6.036, 1.762]
  - [6.189, 3.385]
  - [5.826, 3.419]
  reference: [6.654, 2.339]
  name: static1
- circle:
    center: [5.663, 1.546]
    radius: 0.655
  name: static2
- polygon:
  - [0.914, 3.318]
  - [0.611, 3.132]
  - [0.435, 3.441]
  - [0.392, 3.088]
  - [0.041, 3.143]
  - [0.29, 2.889]
  - [0.028, 2.649]
  - [0.382, 2.686]
  - [0.406, 2.331]
  - [0.598, 2.63]
  - [0.891, 2.428]
  - [0.776, 2.765]
  - [1.117, 2.868]
  - [0.782, 2.988]
  reference: [0.548, 2.883]
  name: static3
- polygon:
  - [2.468, 2.961]
  - [2.072, 2.917]
  - [2.001, 3.31]
  - [1.788, 2.972]
  - [1.437, 3.162]
  - [1.568, 2.785]
  - [1.2, 2.629]
  - [1.577, 2.496]
  - [1.47, 2.111]
  - [1.809, 2.323]
  - [2.043, 2]
  - [2.088, 2.396]
  - [2.487, 2.378]
  - [2.205, 2.661]
  reference: [1.872, 2.65]
  name: static4
- polygon:
  - [3.21, 3.59]
  - [4.886, 2.421]
  - [6.277, 4.415]
  - [5.958, 4.637]
  - [4.79, 2.962]
  - [3.751, 3.686]
  - [4.919, 5.362]
  - [4.601, 5.584]
  reference: [4.743, 4.002]
  name: static5
- polygon:
  - [-2.345, 2.564]
  - [-1.72, 0.744]
  - [0.117, 1.374]
  - [0.003, 1.706]
  - [-1.502, 1.19]
  - [-1.899, 2.346]
  - [-0.394, 2.863]
  - [-0.508, 3.194]
  reference: [-1.114, 1.969]
  name: static6
- polygon:
  - [5.342, 2.902]
  - [5.133, 2.567]
  - [4.838, 2.83]
  - [4.97, 2.457]
  - [4.58, 2.39]
  - [4.954, 2.261]
  - [4.763, 1.915]
  - [5.097, 2.126]
  - [5.249, 1.761]
  - [5.292, 2.154]
  - [5.672, 2.045]
  - [5.391, 2.324]
  - [5.713, 2.553]
  - [5.321, 2.507]
  reference: [5.165, 2.342]
  name: static7
- polygon:
  - [1.55, -0.476]
  - [2.554, 1.125]
  - [2.324, 1.269]
  - [1.465, -0.103]
  - [-0.015, 0.824]
  - [-0.159, 0.595]
  reference: [1.315, 0.414]
  name: static8
- polygon:
  - [4.688, 2.884]
  - [5.972, 1.657]
  - [6.991, 2.723]
  - [6.817, 2.889]
  - [5.964, 1.997]
  - [5.028, 2.892]
  - [5.881, 3.784]
  - [5.707, 3.951]
  reference: [5.84, 2.804]
  name: static9
- polygon:
  - [4.342, -0.564]
  - [4.567, -0.487]
  - [4.772, 0.491]
  - [3.563, 1.236]
  - [3.03, -0.028]
  - [3.333, -0.513]
  reference: [4.042, 0.216]
  name: static10
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: omnidirectional
  seed: 16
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
  shortest_path_length: 11.928971
  obstacles: 11
