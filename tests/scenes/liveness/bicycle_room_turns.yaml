name: bicycle_room_turns
description: 'A car crossing a building of rooms (random_scene(rooms, bicycle, 44)): it starts facing away from its way and turns through two doorways; each turn was legs of 0.5 m at 0.5 m/s with a lock-to-lock swap of 1.2 s standing between them, and the run timed out 0.64 m from the goal.'
dt: 0.2
duration: 35
goal: [5.349, 3.197]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [1.136, 9.249, -2.826, 0]
bounds:
- [-1, -1]
- [10.328, 11.263]
obstacles:
- polygon:
  - [0.1, -0.1]
  - [0.1, 10.363]
  - [-0.1, 10.363]
  - [-0.1, -0.1]
  name: wall_v0_0
- polygon:
  - [4.616, -0.1]
  - [4.616, 3.305]
  - [4.416, 3.305]
  - [4.416, -0.1]
  name: wall_v1_0
- polygon:
  - [4.616, 4.209]
  - [4.616, 8.692]
  - [4.416, 8.692]
  - [4.416, 4.209]
  name: wall_v1_1
- polygon:
  - [4.616, 9.847]
  - [4.616, 10.363]
  - [4.416, 10.363]
  - [4.416, 9.847]
  name: wall_v1_2
- polygon:
  - [9.428, -0.1]
  - [9.428, 10.363]
  - [9.228, 10.363]
  - [9.228, -0.1]
  name: wall_v2_0
- polygon:
  - [-0.1, -0.1]
  - [9.428, -0.1]
  - [9.428, 0.1]
  - [-0.1, 0.1]
  name: wall_h0_0
- polygon:
  - [-0.1, 5.838]
  - [3.068, 5.838]
  - [3.068, 6.038]
  - [-0.1, 6.038]
  name: wall_h1_0
- polygon:
  - [4.038, 5.838]
  - [9.428, 5.838]
  - [9.428, 6.038]
  - [4.038, 6.038]
  name: wall_h1_1
- polygon:
  - [-0.1, 10.163]
  - [9.428, 10.163]
  - [9.428, 10.363]
  - [-0.1, 10.363]
  name: wall_h2_0
- ellipse:
    center: [2.855, 7.55]
    axes: [0.526, 0.317]
    angle: 1.023
  name: room2_0
meta:
  generator: tunnelqp.scenes
  family: rooms
  robot: bicycle
  seed: 44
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
  shortest_path_length: 7.548861
  obstacles: 10
  narrowest_gap: 0.904
