name: bicycle_realign_cycle
description: 'A car in clutter (random_scene(clutter, bicycle, 613) from its state at t = 3.2 s of a CPU-clock run, duration 12 s): facing 0.1-0.3 rad off its way with the wheel at +0.5 rad, the realignment reverses it 10 cm (the nose swings towards the way) and the MPC drives it 10 cm forward with the wheel on the same side (the nose swings back), one realignment run every 0.6 s below every turn threshold: the car stayed within 0.2 m of its start for 11 s.'
dt: 0.2
duration: 12
goal: [1.019, -8.218]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.739, -0.528, -1.439, 0.564]
bounds:
- [-2.773, -10.227]
- [5.507, 1.592]
controller: {}
obstacles:
- circle:
    center: [-0.763, -0.298]
    radius: 0.854
  name: static0
- polygon:
  - [1.459, -5.705]
  - [0.887, -5.856]
  - [0.52, -5.39]
  - [0.365, -5.962]
  - [-0.222, -6.046]
  - [0.196, -6.467]
  - [-0.024, -7.017]
  - [0.549, -6.866]
  - [0.915, -7.331]
  - [1.07, -6.76]
  - [1.657, -6.675]
  - [1.239, -6.255]
  reference: [0.718, -6.361]
  name: static1
- polygon:
  - [3.317, -7.067]
  - [4.507, -5.32]
  - [2.634, -4.044]
  - [2.405, -4.381]
  - [3.94, -5.427]
  - [3.209, -6.501]
  - [1.674, -5.455]
  - [1.444, -5.792]
  reference: [2.975, -5.556]
  name: static2
- ellipse:
    center: [0.166, -8.724]
    axes: [0.516, 0.46]
    angle: 2.086
  name: static3
- circle:
    center: [2.56, -6.776]
    radius: 0.473
  name: static4
- polygon:
  - [0.01, -1.596]
  - [0.366, 0.036]
  - [0.107, 0.093]
  - [-0.193, -1.28]
  - [-1.553, -0.983]
  - [-1.609, -1.243]
  reference: [-0.411, -0.934]
  name: static5
- polygon:
  - [-1.536, -4.383]
  - [-1.411, -4.627]
  - [-1.481, -4.892]
  - [-1.211, -4.848]
  - [-0.981, -4.997]
  - [-0.939, -4.726]
  - [-0.726, -4.553]
  - [-0.971, -4.43]
  - [-1.069, -4.174]
  - [-1.262, -4.369]
  reference: [-1.159, -4.6]
  name: static6
- polygon:
  - [1.288, -3.848]
  - [1.44, -4.242]
  - [1.179, -4.575]
  - [1.601, -4.552]
  - [1.836, -4.903]
  - [1.945, -4.494]
  - [2.351, -4.379]
  - [1.996, -4.15]
  - [2.013, -3.727]
  - [1.685, -3.994]
  reference: [1.733, -4.287]
  name: static7
- polygon:
  - [4.446, -5.922]
  - [2.639, -4.243]
  - [2.396, -4.505]
  - [3.94, -5.94]
  - [2.373, -7.625]
  - [2.635, -7.869]
  reference: [3.24, -6.011]
  name: static8
- polygon:
  - [0.955, -4.758]
  - [1.4, -5.727]
  - [1.685, -5.596]
  - [1.372, -4.912]
  - [2.082, -4.587]
  - [1.951, -4.301]
  reference: [1.435, -4.929]
  name: static9
- polygon:
  - [-0.553, -7.412]
  - [-0.249, -7.444]
  - [-0.266, -7.749]
  - [-0.086, -7.502]
  - [0.169, -7.669]
  - [0.045, -7.39]
  - [0.318, -7.251]
  - [0.014, -7.22]
  - [0.03, -6.915]
  - [-0.149, -7.162]
  - [-0.405, -6.995]
  - [-0.281, -7.274]
  reference: [-0.118, -7.332]
  name: static10
- polygon:
  - [2.127, -5.198]
  - [0.696, -3.339]
  - [0.358, -3.599]
  - [1.529, -5.121]
  - [0.023, -6.28]
  - [0.284, -6.618]
  reference: [1.035, -5.052]
  name: static11
- polygon:
  - [0.453, -5.78]
  - [-1.166, -6.781]
  - [-0.333, -8.128]
  - [-0.112, -7.991]
  - [-0.808, -6.865]
  - [0.368, -6.138]
  - [1.064, -7.263]
  - [1.286, -7.127]
  reference: [0.06, -6.954]
  name: static12
- polygon:
  - [1.641, -7.497]
  - [1.293, -8.84]
  - [2.549, -9.166]
  - [2.617, -8.905]
  - [1.621, -8.646]
  - [1.834, -7.826]
  - [2.83, -8.084]
  - [2.898, -7.823]
  reference: [2.095, -8.331]
  name: static13
- polygon:
  - [1.291, -3.685]
  - [0.546, -3.511]
  - [0.414, -2.757]
  - [0.018, -3.412]
  - [-0.74, -3.305]
  - [-0.239, -3.884]
  - [-0.575, -4.571]
  - [0.13, -4.274]
  - [0.68, -4.806]
  - [0.615, -4.044]
  reference: [0.214, -3.825]
  name: static14
- polygon:
  - [0.217, -6.411]
  - [0.856, -6.188]
  - [-0.051, -5.176]
  reference: [0.422, -5.732]
  name: static15
- polygon:
  - [0.463, -8.298]
  - [-0.052, -5.902]
  - [-0.488, -5.996]
  - [-0.066, -7.955]
  - [-1.773, -8.323]
  - [-1.679, -8.759]
  reference: [-0.423, -7.653]
  name: static16
- polygon:
  - [1.362, -1.59]
  - [1.716, -1.323]
  - [2.071, -1.589]
  - [1.927, -1.17]
  - [2.289, -0.915]
  - [1.846, -0.923]
  - [1.716, -0.499]
  - [1.586, -0.923]
  - [1.143, -0.916]
  - [1.506, -1.17]
  reference: [1.716, -1.102]
  name: static17
- polygon:
  - [2.661, -0.87]
  - [1.809, -0.563]
  - [1.748, -0.733]
  - [2.43, -0.979]
  - [2.103, -1.889]
  - [2.273, -1.95]
  reference: [2.248, -1.128]
  name: static18
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: bicycle
  seed: 613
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
  shortest_path_length: 14.112374
  obstacles: 19
