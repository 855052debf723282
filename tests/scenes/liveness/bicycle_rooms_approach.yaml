name: bicycle_rooms_approach
description: 'A car crossing two rooms to a doorway closed down to rho0/4 (random_scene(rooms, bicycle, 603)): Algorithm 1 took rho0/8 for the doorway at every step, so the car turned and crept through its open start room in a tunnel of a few centimetres and timed out before the doorway (at t = 35 s, (3.7, 2.3)); with the approach rule it drives at rho0 to the doorway''s mouth (t = 9.6 s), passes at rho0/8 and reaches at rho0 again (docs/design/liveness.md, mechanism 34).'
dt: 0.2
duration: 35
goal: [6.798, 2.467]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [1.066, 1.286, -1.392, 0]
bounds:
- [-1, -1]
- [10.121, 5.79]
controller: {}
obstacles:
- polygon:
  - [0.1, -0.1]
  - [0.1, 4.89]
  - [-0.1, 4.89]
  - [-0.1, -0.1]
  name: wall_v0_0
- polygon:
  - [4.861, -0.1]
  - [4.861, 3.688]
  - [4.661, 3.688]
  - [4.661, -0.1]
  name: wall_v1_0
- polygon:
  - [4.861, 4.292]
  - [4.861, 4.89]
  - [4.661, 4.89]
  - [4.661, 4.292]
  name: wall_v1_1
- polygon:
  - [9.221, -0.1]
  - [9.221, 4.89]
  - [9.021, 4.89]
  - [9.021, -0.1]
  name: wall_v2_0
- polygon:
  - [-0.1, -0.1]
  - [9.221, -0.1]
  - [9.221, 0.1]
  - [-0.1, 0.1]
  name: wall_h0_0
- polygon:
  - [-0.1, 4.69]
  - [9.221, 4.69]
  - [9.221, 4.89]
  - [-0.1, 4.89]
  name: wall_h1_0
- polygon:
  - [3.153, 2.18]
  - [2.884, 2.776]
  - [2.842, 2.836]
  - [2.699, 2.617]
  - [2.656, 2.501]
  - [2.864, 2.291]
  reference: [3.031, 2.493]
  motion:
    sinusoidal:
      amplitude: [0.191, 0.379]
      period: 6.738
  name: room0_0
- polygon:
  - [1.513, 2.338]
  - [1.702, 2.699]
  - [2.109, 2.689]
  - [1.89, 3.032]
  - [2.103, 3.38]
  - [1.696, 3.363]
  - [1.501, 3.72]
  - [1.312, 3.359]
  - [0.905, 3.369]
  - [1.124, 3.026]
  - [0.911, 2.678]
  - [1.318, 2.695]
  name: room0_1
- polygon:
  - [7.653, 3.882]
  - [6.865, 4.269]
  - [6.453, 3.43]
  - [6.593, 3.361]
  - [6.936, 4.06]
  - [7.444, 3.811]
  - [7.101, 3.111]
  - [7.241, 3.043]
  reference: [7.053, 3.656]
  motion:
    waypoints:
      points:
      - [7.83, 1.968]
      speed: 0.248
  name: room1_0
meta:
  generator: tunnelqp.scenes
  family: rooms
  robot: bicycle
  seed: 603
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
  shortest_path_length: 7.210998
  obstacles: 9
  narrowest_gap: 0.604
