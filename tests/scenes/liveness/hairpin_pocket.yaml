name: hairpin_pocket
description: "A unicycle among a large cluster (random_scene(clutter, unicycle, 1015)) reaches a notch between two lobes of one star obstacle; the field path runs 0.28 m into the notch and back out along its other wall, within e_max of the robot: the MPC reports optimal with u = 0 for the rest of the run at (-1.31, -3.25)."
dt: 0.2
duration: 40
goal: [-4.42, -4.874]
robot:
  model: unicycle
  radius: 0.25
  v: [0, 1.5]
  omega: [-1.5, 1.5]
  state: [-0.28, 0.214, -2.991]
bounds:
- [-7.306, -6.413]
- [0.72, 1.715]
controller: {}
obstacles:
- circle:
    center: [-0.889, -2.071]
    radius: 0.581
  name: static0
- polygon:
  - [-2.586, -0.927]
  - [-2.44, -0.752]
  - [-2.269, -0.904]
  - [-2.289, -0.676]
  - [-2.062, -0.663]
  - [-2.237, -0.516]
  - [-2.086, -0.346]
  - [-2.313, -0.366]
  - [-2.327, -0.138]
  - [-2.473, -0.313]
  - [-2.644, -0.162]
  - [-2.623, -0.389]
  - [-2.851, -0.403]
  - [-2.676, -0.549]
  - [-2.827, -0.72]
  - [-2.6, -0.7]
  reference: [-2.456, -0.533]
  name: static1
- polygon:
  - [-2.631, -4.073]
  - [-2.522, -3.995]
  - [-2.441, -3.813]
  - [-2.764, -3.375]
  - [-2.88, -3.421]
  - [-3.14, -4.008]
  - [-3.068, -4.032]
  reference: [-2.858, -3.731]
  name: static2
- circle:
    center: [-2.261, -0.295]
    radius: 1.009
  name: static3
- polygon:
  - [-2.934, -4.713]
  - [-2.504, -4.146]
  - [-2.594, -4.078]
  - [-2.956, -4.555]
  - [-3.341, -4.262]
  - [-3.409, -4.352]
  reference: [-2.949, -4.404]
  name: static4
- ellipse:
    center: [-1.804, -4.744]
    axes: [0.699, 0.655]
    angle: 2.552
  name: static5
- polygon:
  - [-3.925, -0.918]
  - [-6.306, -1.077]
  - [-6.135, -3.628]
  - [-5.811, -3.607]
  - [-5.959, -1.38]
  - [-4.228, -1.264]
  - [-4.08, -3.491]
  - [-3.755, -3.47]
  reference: [-5.03, -2.273]
  name: static6
- ellipse:
    center: [-3.831, -1.148]
    axes: [1.155, 1.121]
    angle: 1.758
  name: static7
- polygon:
  - [-2.149, -2.004]
  - [-0.4, -1.278]
  - [-0.586, -0.83]
  - [-1.887, -1.369]
  - [-2.714, 0.625]
  - [-3.162, 0.439]
  reference: [-1.904, -0.948]
  name: static8
- circle:
    center: [-1.415, -1.973]
    radius: 0.328
  name: static9
- polygon:
  - [-2.726, -5.169]
  - [-3.471, -3.4]
  - [-3.79, -4.315]
  reference: [-2.878, -4.163]
  name: static10
- ellipse:
    center: [-3.528, -3.409]
    axes: [0.917, 0.511]
    angle: 1.395
  name: static11
- polygon:
  - [-4.602, -4.073]
  - [-3.533, -4.975]
  - [-3.314, -4.715]
  - [-4.124, -4.032]
  - [-3.471, -3.258]
  - [-3.731, -3.04]
  reference: [-3.955, -4.029]
  name: static12
- polygon:
  - [-2.42, -0.928]
  - [-1.251, -0.159]
  - [-1.17, 0.115]
  - [-1.346, 0.283]
  - [-2.148, 0.688]
  - [-2.873, 0.097]
  reference: [-1.956, -0.263]
  name: static13
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: unicycle
  seed: 1015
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
  shortest_path_length: 9.309784
  obstacles: 14
