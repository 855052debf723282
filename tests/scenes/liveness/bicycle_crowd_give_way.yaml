name: bicycle_crowd_give_way
description: campaign episode crowd/bicycle/3053 (frozen clock; liveness.md 47) - boxed in by held walkers on main, the car gives way out of their lanes
dt: 0.2
duration: 40
goal: [9.334, -4.332]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.276, -0.979, -0.739, 0]
bounds:
- [-4.224, -8.832]
- [13.834, 3.521]
controller: {budget_clock: frozen}
obstacles:
- circle:
    center: [4.156, -5.045]
    radius: 0.299
  motion:
    velocity: [0.164, 0.217]
  name: person0
- circle:
    center: [4.172, -1.77]
    radius: 0.245
  motion:
    sinusoidal:
      amplitude: [0.272, 0.552]
      period: 8.162
  name: person1
- circle:
    center: [0.182, -3.427]
    radius: 0.44
  motion:
    velocity: [0.281, 0.289]
  name: person2
- circle:
    center: [4.342, 0.665]
    radius: 0.233
  motion:
    velocity: [-0.065, -0.216]
  name: person3
- circle:
    center: [7.043, -5.819]
    radius: 0.436
  motion:
    velocity: [0.1, 0.229]
  name: person4
- circle:
    center: [14.586, 5.3]
    radius: 0.339
  motion:
    velocity: [-0.585, -0.639]
  name: person5
- circle:
    center: [5.221, -2.815]
    radius: 0.259
  motion:
    sinusoidal:
      amplitude: [0.237, 0.236]
      period: 9.885
  name: person6
- circle:
    center: [4.086, -18.528]
    radius: 0.229
  motion:
    velocity: [-0.125, 0.991]
  name: person7
- circle:
    center: [2.006, -1.808]
    radius: 0.264
  motion:
    velocity: [0.201, 0.932]
  name: person8
- circle:
    center: [3.41, -2.539]
    radius: 0.31
  motion:
    velocity: [0.133, 0.832]
  name: person9
- circle:
    center: [7.908, -0.066]
    radius: 0.498
  motion:
    velocity: [-0.568, -0.745]
  name: person10
- circle:
    center: [3.76, -1.285]
    radius: 0.254
  motion:
    sinusoidal:
      amplitude: [0.598, 0.684]
      period: 13.1
  name: person11
- circle:
    center: [6.644, -20.453]
    radius: 0.355
  motion:
    velocity: [0.006, 0.991]
  name: person12
- circle:
    center: [5.016, -10.895]
    radius: 0.332
  motion:
    velocity: [-0.095, 0.697]
  name: person13
- circle:
    center: [8.601, 2.207]
    radius: 0.205
  motion:
    velocity: [-0.263, -0.48]
  name: person14
- circle:
    center: [9.188, 3.865]
    radius: 0.468
  motion:
    velocity: [-0.454, -0.561]
  name: person15
- circle:
    center: [7.42, 0.174]
    radius: 0.41
  motion:
    velocity: [-0.399, -0.389]
  name: person16
- circle:
    center: [11.995, 9.4]
    radius: 0.296
  motion:
    velocity: [-0.482, -0.761]
  name: person17
- circle:
    center: [4.321, 1.949]
    radius: 0.37
  motion:
    velocity: [-0.087, -0.189]
  name: person18
meta:
  generator: tunnelqp.scenes
  family: crowd
  robot: bicycle
  seed: 3053
  knobs:
    n_obstacles: [10, 40]
    radius: [0.2, 0.5]
    distance: [8.0, 14.0]
    min_speed: 0.2
    max_speed: 1.0
    p_sinusoidal: 0.25
    crossing_window: 20.0
    pedestrians: [crossing]
    margin: 0.1
    heading_noise: 0.7853981633974483
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 9.790982
  obstacles: 19
