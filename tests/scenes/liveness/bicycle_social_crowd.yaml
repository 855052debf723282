name: bicycle_social_crowd
description: 'regression (docs/design/continuous_time.md section 6): the aware car among social-force walkers, stuck in multi-point turns while the walkers speed-cap sweeps narrowed its world; crowd/bicycle/5: 18 moving circles crossing a 9.7 m line (18 social-force walkers)'
dt: 0.2
duration: 40
goal: [-9.062, -0.318]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.61, 0.616, 2.537, 0]
bounds:
- [-13.562, -4.818]
- [5.11, 5.116]
controller: {v_obs_max: 1000000000}
obstacles:
- circle:
    center: [-1.858, -2.423]
    radius: 0.323
  motion:
    social_force:
      goal: [0.443, 3.401]
      speed: 0.999
  name: person0
- circle:
    center: [-2.506, -1.964]
    radius: 0.27
  motion:
    social_force:
      goal: [-4.94, 2.36]
      speed: 0.875
  name: person1
- circle:
    center: [-4.818, 2.053]
    radius: 0.348
  motion:
    social_force:
      goal: [-6.368, -2.019]
      speed: 0.644
  name: person2
- circle:
    center: [0.885, -2.835]
    radius: 0.464
  motion:
    social_force:
      goal: [-2.593, 3.784]
      speed: 0.382
  name: person3
- circle:
    center: [-1.351, 3.133]
    radius: 0.462
  motion:
    social_force:
      goal: [0.35, -2.115]
      speed: 0.201
  name: person4
- circle:
    center: [-2.688, 2.083]
    radius: 0.331
  motion:
    social_force:
      goal: [-1.172, -1.341]
      speed: 0.453
  name: person5
- circle:
    center: [-2.913, -1.922]
    radius: 0.41
  motion:
    social_force:
      goal: [-4.743, 2.297]
      speed: 0.388
  name: person6
- circle:
    center: [-4.967, -3.627]
    radius: 0.44
  motion:
    social_force:
      goal: [-3.595, 3.915]
      speed: 0.212
  name: person7
- circle:
    center: [-6.79, 2.388]
    radius: 0.226
  motion:
    social_force:
      goal: [-7, -2.605]
      speed: 0.961
  name: person8
- circle:
    center: [-5.759, 3.124]
    radius: 0.481
  motion:
    social_force:
      goal: [-3.562, -2.91]
      speed: 0.74
  name: person9
- circle:
    center: [-1.294, -2.778]
    radius: 0.339
  motion:
    social_force:
      goal: [-2.854, 3.492]
      speed: 0.286
  name: person10
- circle:
    center: [-4.047, -3.166]
    radius: 0.391
  motion:
    social_force:
      goal: [-2.494, 3.649]
      speed: 0.512
  name: person11
- circle:
    center: [-6.722, 3.878]
    radius: 0.314
  motion:
    social_force:
      goal: [-5.031, -3.899]
      speed: 0.953
  name: person12
- circle:
    center: [-5.83, -2.458]
    radius: 0.417
  motion:
    social_force:
      goal: [-7.401, 2.295]
      speed: 0.878
  name: person13
- circle:
    center: [-2.702, -1.936]
    radius: 0.366
  motion:
    social_force:
      goal: [-5.433, 2.265]
      speed: 0.454
  name: person14
- circle:
    center: [-2.393, -1.766]
    radius: 0.2
  motion:
    social_force:
      goal: [-4.824, 2.183]
      speed: 0.939
  name: person15
- circle:
    center: [-2.868, 2.661]
    radius: 0.497
  motion:
    social_force:
      goal: [-0.751, -1.897]
      speed: 0.326
  name: person16
- circle:
    center: [-6.402, 1.943]
    radius: 0.222
  motion:
    social_force:
      goal: [-7.591, -2.18]
      speed: 0.622
  name: person17
meta:
  generator: tunnelqp.scenes
  family: crowd
  robot: bicycle
  seed: 5
  knobs:
    n_obstacles: [10, 40]
    radius: [0.2, 0.5]
    distance: [8.0, 14.0]
    min_speed: 0.2
    max_speed: 1.0
    p_sinusoidal: 0.25
    crossing_window: 20.0
    pedestrians: [social_force]
    margin: 0.1
    heading_noise: 0.7853981633974483
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 9.716992
  obstacles: 18
holds: false
