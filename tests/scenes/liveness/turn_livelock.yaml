name: turn_livelock
description: "A unicycle wedged between two obstacles (random_scene(clutter, unicycle, 4770), 0.146 m from both at rho = 0.15, r0 3.6 mm from p), heading 1.6 rad away from its path: the MPC turns it in place towards the path (omega = -1.5), the escape (standing within rho, no move gains clearance) turns it back towards r0 - p (omega = +1.5), step after step; it never leaves the start."
dt: 0.2
duration: 40
goal: [7.714, -1.758]
robot:
  model: unicycle
  radius: 0.25
  v: [0, 1.5]
  omega: [-1.5, 1.5]
  state: [-0.253, 0.24, -0.562]
bounds:
- [-3.132, -4.201]
- [9.278, 4.023]
controller: {}
obstacles:
- polygon:
  - [7.258, -0.093]
  - [6.699, -0.067]
  - [6.694, -0.199]
  - [7.12, -0.219]
  - [7.093, -0.83]
  - [7.224, -0.836]
  reference: [7.061, -0.332]
  name: static0
- polygon:
  - [1.289, 1.54]
  - [1.208, 2.085]
  - [1.73, 2.259]
  - [1.218, 2.461]
  - [1.328, 3]
  - [0.898, 2.658]
  - [0.486, 3.023]
  - [0.567, 2.478]
  - [0.045, 2.304]
  - [0.557, 2.102]
  - [0.447, 1.563]
  - [0.877, 1.905]
  reference: [0.887, 2.281]
  name: static1
- polygon:
  - [-1.707, -2.2]
  - [-1.112, -1.781]
  - [-0.847, -2.458]
  - [-0.723, -1.742]
  - [-0.057, -2.033]
  - [-0.475, -1.438]
  - [0.201, -1.173]
  - [-0.515, -1.049]
  - [-0.224, -0.383]
  - [-0.818, -0.801]
  - [-1.083, -0.125]
  - [-1.208, -0.841]
  - [-1.874, -0.55]
  - [-1.455, -1.144]
  - [-2.132, -1.41]
  - [-1.416, -1.534]
  reference: [-0.965, -1.291]
  name: static2
- polygon:
  - [5.42, -2.48]
  - [5.527, -1.904]
  - [6.096, -1.758]
  - [5.58, -1.479]
  - [5.617, -0.893]
  - [5.192, -1.297]
  - [4.647, -1.081]
  - [4.899, -1.61]
  - [4.525, -2.062]
  - [5.107, -1.985]
  reference: [5.261, -1.655]
  name: static3
- circle:
    center: [5.863, -1.255]
    radius: 0.845
  name: static4
- polygon:
  - [2.844, 0.288]
  - [2.65, -1.234]
  - [2.966, -1.274]
  - [3.12, -0.068]
  - [4.632, -0.26]
  - [4.672, 0.055]
  reference: [3.389, -0.297]
  name: static5
- polygon:
  - [2.494, -2.359]
  - [2.885, -2.059]
  - [2.478, -0.961]
  - [2.185, -0.995]
  - [1.662, -1.394]
  reference: [2.297, -1.714]
  name: static6
- ellipse:
    center: [5.48, 0.103]
    axes: [0.428, 0.213]
    angle: 1.699
  name: static7
- polygon:
  - [-0.496, 1.069]
  - [0.323, 0.173]
  - [0.537, 0.369]
  - [-0.087, 1.051]
  - [0.648, 1.722]
  - [0.452, 1.937]
  reference: [0.093, 1.06]
  name: static8
- polygon:
  - [5.534, -1.186]
  - [6.18, -0.538]
  - [5.548, 0.093]
  - [5.424, -0.031]
  - [5.933, -0.539]
  - [5.534, -0.939]
  - [5.025, -0.431]
  - [4.902, -0.555]
  reference: [5.541, -0.547]
  name: static9
- circle:
    center: [0.181, 0.903]
    radius: 0.405
  name: static10
- polygon:
  - [5.456, -2.444]
  - [4.923, -2.265]
  - [4.86, -2.428]
  reference: [5.209, -2.455]
  name: static11
- polygon:
  - [3.519, 0.557]
  - [3.187, 0.147]
  - [2.83, 0.535]
  - [2.943, 0.02]
  - [2.417, -0.017]
  - [2.891, -0.25]
  - [2.592, -0.685]
  - [3.069, -0.46]
  - [3.222, -0.964]
  - [3.344, -0.451]
  - [3.834, -0.646]
  - [3.508, -0.231]
  - [3.966, 0.031]
  - [3.439, 0.035]
  reference: [3.197, -0.17]
  name: static12
- circle:
    center: [7.749, -0.386]
    radius: 0.528
  name: static13
- ellipse:
    center: [0.877, -2.454]
    axes: [0.754, 0.668]
    angle: 1.881
  name: static14
- polygon:
  - [-1.902, -1.75]
  - [-0.302, -2.755]
  - [0.605, -1.311]
  - [0.331, -1.139]
  - [-0.403, -2.309]
  - [-1.457, -1.648]
  - [-0.722, -0.478]
  - [-0.995, -0.306]
  reference: [-0.648, -1.53]
  name: static15
- ellipse:
    center: [2.42, 1.296]
    axes: [0.379, 0.211]
    angle: 1.729
  name: static16
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: unicycle
  seed: 4770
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
  shortest_path_length: 9.404924
  obstacles: 17
