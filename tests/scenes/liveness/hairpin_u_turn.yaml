name: hairpin_u_turn
description: "A unicycle (random_scene(clutter, unicycle, 1135)) whose field path turns back in three short legs (south, west, north) within 0.3 m: the MPC plans to stand now and move from the next step on (procrastination) at every step, at (-5.36, 4.16), for the rest of the run."
dt: 0.2
duration: 45
goal: [-8.536, 3.183]
robot:
  model: unicycle
  radius: 0.25
  v: [0, 1.5]
  omega: [-1.5, 1.5]
  state: [0.437, 0.096, -2.901]
bounds:
- [-9.606, -2.8]
- [1.437, 5.775]
controller: {}
obstacles:
- polygon:
  - [-3.619, 0.677]
  - [-4.317, 0.648]
  - [-4.309, 0.473]
  - [-3.787, 0.494]
  - [-3.762, -0.109]
  - [-3.586, -0.102]
  reference: [-3.841, 0.407]
  name: static0
- polygon:
  - [-4.676, 4.18]
  - [-4.846, 2.64]
  - [-4.545, 2.607]
  - [-4.408, 3.845]
  - [-3.33, 3.725]
  - [-3.297, 4.027]
  reference: [-4.273, 3.616]
  name: static1
- polygon:
  - [-6.58, 3.048]
  - [-6.187, 4.266]
  - [-6.464, 4.356]
  - [-6.768, 3.415]
  - [-7.677, 3.709]
  - [-7.766, 3.431]
  reference: [-6.844, 3.582]
  name: static2
- circle:
    center: [-2.944, -0.876]
    radius: 0.923
  name: static3
- polygon:
  - [-5.319, -1.064]
  - [-3.814, 0.42]
  - [-5.39, 2.017]
  - [-5.598, 1.812]
  - [-4.228, 0.423]
  - [-5.316, -0.651]
  - [-6.687, 0.738]
  - [-6.895, 0.533]
  reference: [-5.355, 0.477]
  name: static4
- polygon:
  - [-3.138, 1.926]
  - [-1.751, 2.525]
  - [-2.442, 2.997]
  - [-2.838, 2.958]
  - [-3.137, 2.037]
  reference: [-2.485, 2.323]
  name: static5
- ellipse:
    center: [-4.419, 1.072]
    axes: [1.138, 0.986]
    angle: 2.981
  name: static6
- ellipse:
    center: [-7.755, 2.117]
    axes: [0.887, 0.738]
    angle: 0.538
  name: static7
- polygon:
  - [-8.016, 4.125]
  - [-8.271, 4.775]
  - [-8.316, 4.337]
  reference: [-8.098, 4.534]
  name: static8
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: unicycle
  seed: 1135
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
  shortest_path_length: 11.382253
  obstacles: 9
