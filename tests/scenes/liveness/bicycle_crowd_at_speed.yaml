name: bicycle_crowd_at_speed
description: 'regression (docs/design/liveness.md, the ninth session''s reactive crowds): the aware car among social-force walkers, multi-point turns started at speed for ''no progress'' on a path whose length changes with the walkers; crowd/bicycle/1 (pedestrians=social_force), 28 s'
dt: 0.2
duration: 28
goal: [8.474, 11.677]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.024, 0.901, 0.61, 0]
bounds:
- [-4.476, -3.599]
- [12.974, 16.177]
controller: {v_obs_max: 1000000000}
obstacles:
- circle:
    center: [0.868, 7.453]
    radius: 0.448
  motion:
    social_force:
      goal: [6.403, 3.559]
      speed: 0.222
  name: person0
- circle:
    center: [1.916, 6.225]
    radius: 0.361
  motion:
    social_force:
      goal: [4.28, 3.417]
      speed: 0.563
  name: person1
- circle:
    center: [3.588, 1.99]
    radius: 0.321
  motion:
    social_force:
      goal: [0.9, 5.476]
      speed: 0.8
  name: person2
- circle:
    center: [9.492, 9.52]
    radius: 0.346
  motion:
    social_force:
      goal: [5.506, 11.346]
      speed: 0.633
  name: person3
- circle:
    center: [9.864, 8.493]
    radius: 0.248
  motion:
    social_force:
      goal: [4.987, 12.187]
      speed: 0.293
  name: person4
- circle:
    center: [6.102, 4.849]
    radius: 0.433
  motion:
    social_force:
      goal: [3.924, 9.677]
      speed: 0.623
  name: person5
- circle:
    center: [7.261, 6.881]
    radius: 0.219
  motion:
    social_force:
      goal: [3.147, 8.134]
      speed: 0.674
  name: person6
- circle:
    center: [7.582, 4.989]
    radius: 0.452
  motion:
    social_force:
      goal: [1.044, 7.753]
      speed: 0.318
  name: person7
- circle:
    center: [7.279, 7.112]
    radius: 0.405
  motion:
    social_force:
      goal: [5.101, 10.416]
      speed: 0.842
  name: person8
- circle:
    center: [8.756, 8.767]
    radius: 0.224
  motion:
    social_force:
      goal: [4.545, 9.936]
      speed: 0.578
  name: person9
- circle:
    center: [7.234, 6.617]
    radius: 0.202
  motion:
    social_force:
      goal: [3.234, 8.474]
      speed: 0.868
  name: person10
- circle:
    center: [7.853, 7.007]
    radius: 0.265
  motion:
    social_force:
      goal: [2.529, 7.973]
      speed: 0.32
  name: person11
- circle:
    center: [6.405, 3.901]
    radius: 0.468
  motion:
    social_force:
      goal: [1.048, 7.344]
      speed: 0.22
  name: person12
- circle:
    center: [3.451, 10.738]
    radius: 0.476
  motion:
    social_force:
      goal: [9.466, 7.475]
      speed: 0.396
  name: person13
- circle:
    center: [7.316, 7.422]
    radius: 0.264
  motion:
    social_force:
      goal: [5.661, 10.868]
      speed: 0.86
  name: person14
- circle:
    center: [2.194, 5.985]
    radius: 0.313
  motion:
    social_force:
      goal: [3.826, 3.433]
      speed: 0.517
  name: person15
- circle:
    center: [4.877, 3.451]
    radius: 0.279
  motion:
    social_force:
      goal: [2.556, 7.769]
      speed: 0.707
  name: person16
- circle:
    center: [1.901, 8.591]
    radius: 0.418
  motion:
    social_force:
      goal: [8.677, 6.64]
      speed: 0.706
  name: person17
- circle:
    center: [3.375, 8.42]
    radius: 0.303
  motion:
    social_force:
      goal: [5.713, 4.911]
      speed: 0.997
  name: person18
- circle:
    center: [3.049, 1.918]
    radius: 0.277
  motion:
    social_force:
      goal: [-0.322, 3.301]
      speed: 0.758
  name: person19
- circle:
    center: [1.1, 7.009]
    radius: 0.313
  motion:
    social_force:
      goal: [6.329, 4.205]
      speed: 0.565
  name: person20
- circle:
    center: [7.115, 7.073]
    radius: 0.452
  motion:
    social_force:
      goal: [4.445, 9.41]
      speed: 0.494
  name: person21
- circle:
    center: [0.867, 6.654]
    radius: 0.261
  motion:
    social_force:
      goal: [4.708, 2.197]
      speed: 0.45
  name: person22
- circle:
    center: [2.601, 10.112]
    radius: 0.492
  motion:
    social_force:
      goal: [9.61, 7.202]
      speed: 0.678
  name: person23
- circle:
    center: [5.159, 4.474]
    radius: 0.407
  motion:
    social_force:
      goal: [3.344, 8.11]
      speed: 0.591
  name: person24
- circle:
    center: [2.496, 8.51]
    radius: 0.24
  motion:
    social_force:
      goal: [6.084, 4.173]
      speed: 0.815
  name: person25
- circle:
    center: [9.994, 7.784]
    radius: 0.245
  motion:
    social_force:
      goal: [4.79, 12.81]
      speed: 0.436
  name: person26
- circle:
    center: [8.396, 5.775]
    radius: 0.237
  motion:
    social_force:
      goal: [3.26, 10.831]
      speed: 0.386
  name: person27
- circle:
    center: [5.044, 11.808]
    radius: 0.317
  motion:
    social_force:
      goal: [9.872, 8.955]
      speed: 0.755
  name: person28
- circle:
    center: [5.44, 2.572]
    radius: 0.293
  motion:
    social_force:
      goal: [1.646, 8.205]
      speed: 0.991
  name: person29
- circle:
    center: [7.149, 5.549]
    radius: 0.308
  motion:
    social_force:
      goal: [3.263, 9.468]
      speed: 0.505
  name: person30
- circle:
    center: [5.847, 4.208]
    radius: 0.205
  motion:
    social_force:
      goal: [2.564, 8.259]
      speed: 0.799
  name: person31
- circle:
    center: [8.543, 6.098]
    radius: 0.263
  motion:
    social_force:
      goal: [5.431, 13.463]
      speed: 0.443
  name: person32
- circle:
    center: [4.343, 10.111]
    radius: 0.279
  motion:
    social_force:
      goal: [8.874, 8.485]
      speed: 0.704
  name: person33
- circle:
    center: [3.071, 0.43]
    radius: 0.428
  motion:
    social_force:
      goal: [-0.975, 3.984]
      speed: 0.497
  name: person34
- circle:
    center: [0.237, 6.021]
    radius: 0.238
  motion:
    social_force:
      goal: [4.51, 1.773]
      speed: 0.833
  name: person35
meta:
  generator: tunnelqp.scenes
  family: crowd
  robot: bicycle
  seed: 1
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
  shortest_path_length: 13.693965
  obstacles: 36
holds: false
