name: bicycle_room_turns
description: 'A car crossing a building of rooms (random_scene(rooms, bicycle, 5354)): it turns at the start and at doorways; each turn was legs of 0.5 m at 0.5 m/s, started in the way''s gear whatever the wheel, with lock-to-lock swaps of 1.2 s standing between them (also towards gears blocked at their lock), and the run timed out.'
dt: 0.2
duration: 30
goal: [3.095, 2.361]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [8.807, 1.985, 2.229, 0]
bounds:
- [-1, -1]
- [10.54, 5.839]
obstacles:
- polygon:
  - [0.1, -0.1]
  - [0.1, 4.939]
  - [-0.1, 4.939]
  - [-0.1, -0.1]
  name: wall_v0_0
- polygon:
  - [5.029, -0.1]
  - [5.029, 1.707]
  - [4.829, 1.707]
  - [4.829, -0.1]
  name: wall_v1_0
- polygon:
  - [5.029, 2.323]
  - [5.029, 4.939]
  - [4.829, 4.939]
  - [4.829, 2.323]
  name: wall_v1_1
- polygon:
  - [9.64, -0.1]
  - [9.64, 4.939]
  - [9.44, 4.939]
  - [9.44, -0.1]
  name: wall_v2_0
- polygon:
  - [-0.1, -0.1]
  - [9.64, -0.1]
  - [9.64, 0.1]
  - [-0.1, 0.1]
  name: wall_h0_0
- polygon:
  - [-0.1, 4.739]
  - [9.64, 4.739]
  - [9.64, 4.939]
  - [-0.1, 4.939]
  name: wall_h1_0
- circle:
    center: [1.247, 1.4]
    radius: 0.502
  name: room0_0
meta:
  generator: tunnelqp.scenes
  family: rooms
  robot: bicycle
  seed: 5354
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
  shortest_path_length: 5.737236
  obstacles: 7
  narrowest_gap: 0.616
