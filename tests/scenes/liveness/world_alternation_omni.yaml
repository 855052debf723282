name: world_alternation_omni
description: "dynamic/omnidirectional/379 (campaign seed 379): the star world closes the gap the fallback route takes; the two worlds alternated every step and the robot dithered for 30 s (docs/design/liveness.md, mechanism 30)"
dt: 0.2
duration: 40
goal: [6.176, 6.022]
robot:
  model: omnidirectional
  radius: 0.25
  vmax: 1
  state: [0.236, 0.148]
bounds:
- [-1.989, -3]
- [9.439, 9.572]
controller:
  R: [10, 10]
obstacles:
- polygon:
  - [4.029, 6.554]
  - [3.739, 7.122]
  - [3.178, 6.836]
  - [3.229, 6.734]
  - [3.69, 6.969]
  - [3.876, 6.604]
  - [3.416, 6.369]
  - [3.467, 6.268]
  reference: [3.603, 6.695]
  name: static0
- polygon:
  - [5.289, 7.572]
  - [4.743, 5.318]
  - [5.199, 5.208]
  - [5.635, 7.005]
  - [7.329, 6.594]
  - [7.439, 7.05]
  reference: [5.824, 6.647]
  name: static1
- polygon:
  - [0.69, 4.593]
  - [0.011, 2.728]
  - [0.417, 2.581]
  - [0.948, 4.039]
  - [2.197, 3.584]
  - [2.345, 3.99]
  reference: [1.015, 3.77]
  name: static2
- polygon:
  - [1.052, 1.888]
  - [1.432, 2.539]
  - [0.615, 3.222]
  - [0.389, 2.983]
  - [0.21, 1.975]
  reference: [0.643, 2.439]
  name: static3
- circle:
    center: [3.882, 1.389]
    radius: 0.623
  name: static4
- circle:
    center: [4.195, 6.366]
    radius: 1.093
  name: static5
- ellipse:
    center: [1.467, -0.559]
    axes: [0.447, 0.301]
    angle: 1.791
  name: static6
- polygon:
  - [6.183, 1.482]
  - [6.348, 2.17]
  - [7.042, 2.308]
  - [6.438, 2.677]
  - [6.522, 3.38]
  - [5.984, 2.92]
  - [5.342, 3.217]
  - [5.613, 2.563]
  - [5.132, 2.044]
  - [5.838, 2.1]
  reference: [6.044, 2.486]
  name: static7
- circle:
    center: [5.934, 3.396]
    radius: 0.552
  name: static8
- circle:
    center: [0.896, 1.593]
    radius: 0.305
  motion:
    interval:
    - - 2.604
      - [2.295, -0.002]
    - - 8.627
      - [3.199, 4.657]
  name: moving0
- ellipse:
    center: [4.472, 2.175]
    axes: [0.68, 0.288]
    angle: 0.575
  motion:
    waypoints:
      points:
      - [1.786, 1.429]
      - [-0.693, 0.8]
      speed: 0.404
  name: moving1
- circle:
    center: [2.61, 2.49]
    radius: 0.495
  motion:
    sinusoidal:
      amplitude: [-0.498, 0.166]
      period: 4.1
  name: moving2
meta:
  generator: tunnelqp.scenes
  family: dynamic
  robot: omnidirectional
  seed: 379
  knobs:
    n_obstacles: [2, 12]
    size: [0.3, 1.2]
    distance: [6.0, 12.0]
    spread: 2.5
    shapes: [circle, ellipse, convex, u, l, star]
    n_moving: [1, 6]
    moving_size: [0.25, 0.7]
    motions: [velocity, waypoints, interval, sinusoidal]
    max_speed: 1.0
    p_rotate: 0.3
    max_rotation: 0.5
    margin: 0.1
    heading_noise: 0.7853981633974483
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 8.494575
  obstacles: 12
