name: bicycle_certificate_stand
description: 'A car in a building of six rooms (random_scene(rooms, bicycle, 179) from its state at t = 9 s of a CPU-clock run): past a doorway, 0.35 m from the jamb and within 0.3 rad of its way, the MPC''s first input fails its certificate at every step, the stand-still fallback leaves the state as it was, no escape gains clearance and no turn threshold is met, so the car stood on certificate fallbacks until the timeout.'
dt: 0.2
duration: 60
goal: [0.907, 8.95]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [12.456186868202458, 1.8792901726937477, 2.361365857345715, -0.5796043611467825]
bounds:
- [-1, -1]
- [17.06, 10.753]
controller: {}
obstacles:
- polygon:
  - [0.1, -0.1]
  - [0.1, 9.853]
  - [-0.1, 9.853]
  - [-0.1, -0.1]
  name: wall_v0_0
- polygon:
  - [5.981, -0.1]
  - [5.981, 8.228]
  - [5.781, 8.228]
  - [5.781, -0.1]
  name: wall_v1_0
- polygon:
  - [5.981, 8.835]
  - [5.981, 9.853]
  - [5.781, 9.853]
  - [5.781, 8.835]
  name: wall_v1_1
- polygon:
  - [11.903, -0.1]
  - [11.903, 2.367]
  - [11.703, 2.367]
  - [11.703, -0.1]
  name: wall_v2_0
- polygon:
  - [11.903, 3.806]
  - [11.903, 9.853]
  - [11.703, 9.853]
  - [11.703, 3.806]
  name: wall_v2_1
- polygon:
  - [16.16, -0.1]
  - [16.16, 9.853]
  - [15.96, 9.853]
  - [15.96, -0.1]
  name: wall_v3_0
- polygon:
  - [-0.1, -0.1]
  - [16.16, -0.1]
  - [16.16, 0.1]
  - [-0.1, 0.1]
  name: wall_h0_0
- polygon:
  - [-0.1, 5.369]
  - [3.678, 5.369]
  - [3.678, 5.569]
  - [-0.1, 5.569]
  name: wall_h1_0
- polygon:
  - [4.338, 5.369]
  - [6.556, 5.369]
  - [6.556, 5.569]
  - [4.338, 5.569]
  name: wall_h1_1
- polygon:
  - [7.252, 5.369]
  - [13.811, 5.369]
  - [13.811, 5.569]
  - [7.252, 5.569]
  name: wall_h1_2
- polygon:
  - [15.052, 5.369]
  - [16.16, 5.369]
  - [16.16, 5.569]
  - [15.052, 5.569]
  name: wall_h1_3
- polygon:
  - [-0.1, 9.653]
  - [16.16, 9.653]
  - [16.16, 9.853]
  - [-0.1, 9.853]
  name: wall_h2_0
- polygon:
  - [4.547, 1.105]
  - [4.707, 1.702]
  - [4.597, 1.731]
  - [4.467, 1.244]
  - [3.957, 1.38]
  - [3.928, 1.27]
  reference: [4.394, 1.359]
  motion:
    waypoints:
      points:
      - [2.274, 4.078]
      speed: 0.483
  name: room0_0
- polygon:
  - [2.568, 1.299]
  - [3.696, 1.061]
  - [3.974, 2.375]
  - [3.825, 2.406]
  - [3.579, 1.241]
  - [2.749, 1.417]
  - [2.995, 2.581]
  - [2.846, 2.613]
  reference: [3.271, 1.837]
  name: room0_1
- circle:
    center: [4.743, 6.786]
    radius: 0.626
  name: room3_0
- polygon:
  - [2.194, 6.933]
  - [3.232, 6.543]
  - [3.552, 7.395]
  - [3.366, 7.465]
  - [3.116, 6.798]
  - [2.449, 7.049]
  - [2.699, 7.715]
  - [2.514, 7.785]
  reference: [2.873, 7.164]
  name: room3_1
- polygon:
  - [2.567, 7.468]
  - [3.051, 8.01]
  - [2.95, 8.101]
  - [2.556, 7.66]
  - [2.183, 7.994]
  - [2.092, 7.892]
  reference: [2.57, 7.79]
  motion:
    waypoints:
      points:
      - [1.064, 7.282]
      - [4.651, 6.564]
      speed: 0.557
    rotation_rate: 0.238
  name: room3_2
- circle:
    center: [8.95, 7.638]
    radius: 0.573
  motion:
    sinusoidal:
      amplitude: [0.431, -0.134]
      period: 4.896
    rotation_rate: 0.208
  name: room4_0
- polygon:
  - [10.12, 7.476]
  - [10.339, 6.874]
  - [10.473, 6.923]
  - [10.303, 7.391]
  - [10.997, 7.644]
  - [10.948, 7.778]
  reference: [10.469, 7.376]
  name: room4_1
- polygon:
  - [10.163, 7.11]
  - [9.994, 6.894]
  - [9.721, 6.909]
  - [9.874, 6.682]
  - [9.775, 6.426]
  - [10.038, 6.502]
  - [10.251, 6.329]
  - [10.26, 6.603]
  - [10.491, 6.751]
  - [10.233, 6.845]
  reference: [10.08, 6.705]
  name: room4_2
- polygon:
  - [13.767, 5.981]
  - [14.34, 6.666]
  - [14.16, 6.825]
  - [13.856, 6.901]
  - [13.559, 6.564]
  - [13.575, 6.436]
  reference: [13.916, 6.42]
  name: room5_0
- polygon:
  - [13.658, 6.855]
  - [14.036, 7.391]
  - [13.724, 7.487]
  - [13.48, 7.355]
  - [13.497, 7.251]
  reference: [13.828, 7.137]
  name: room5_1
meta:
  generator: tunnelqp.scenes
  family: rooms
  robot: bicycle
  seed: 179
  knobs:
    rows: [1, 2]
    cols: [2, 3]
    room_size: [4.0, 6.0]
    door: [1.2, 3.0]
    p_extra_door: 0.3
    distance: 5.0
    n_inside: [0, 3]
    inside_size: [0.3, 0.7]
    shapes: [circle, ellipse, convex, u, l, star]
    p_moving: 0.3
    max_speed: 0.6
    p_rotate: 0.3
    margin: 0.1
    heading_noise: 3.141592653589793
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 16.249898
  obstacles: 22
  narrowest_gap: 0.607
