name: bicycle_door_inside_turn
description: 'A car in a building of three rooms (random_scene(rooms, bicycle, 74)):
  at its doorways the route''s waypoint lies 0.2-0.6 m ahead inside the car''s turning
  circle and slides along the jamb as the car moves; the MPC drove at the lock after
  it and crept, the turn started only then, and the run timed out.'
dt: 0.2
duration: 30
goal:
- 4.448
- 3.759
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v:
  - -0.5
  - 1.5
  steering_rate:
  - -1
  - 1
  max_steering: 0.6
  state:
  - 9.729
  - 3.047
  - -0.009
  - 0
bounds:
- - -1
  - -1
- - 16.732
  - 6.13
controller: {}
obstacles:
- polygon:
  - - 0.1
    - -0.1
  - - 0.1
    - 5.23
  - - -0.1
    - 5.23
  - - -0.1
    - -0.1
  name: wall_v0_0
- polygon:
  - - 5.141
    - -0.1
  - - 5.141
    - 3.238
  - - 4.941
    - 3.238
  - - 4.941
    - -0.1
  name: wall_v1_0
- polygon:
  - - 5.141
    - 3.842
  - - 5.141
    - 5.23
  - - 4.941
    - 5.23
  - - 4.941
    - 3.842
  name: wall_v1_1
- polygon:
  - - 10.494
    - -0.1
  - - 10.494
    - 2.679
  - - 10.294
    - 2.679
  - - 10.294
    - -0.1
  name: wall_v2_0
- polygon:
  - - 10.494
    - 4.151
  - - 10.494
    - 5.23
  - - 10.294
    - 5.23
  - - 10.294
    - 4.151
  name: wall_v2_1
- polygon:
  - - 15.832
    - -0.1
  - - 15.832
    - 5.23
  - - 15.632
    - 5.23
  - - 15.632
    - -0.1
  name: wall_v3_0
- polygon:
  - - -0.1
    - -0.1
  - - 15.832
    - -0.1
  - - 15.832
    - 0.1
  - - -0.1
    - 0.1
  name: wall_h0_0
- polygon:
  - - -0.1
    - 5.03
  - - 15.832
    - 5.03
  - - 15.832
    - 5.23
  - - -0.1
    - 5.23
  name: wall_h1_0
- polygon:
  - - 4.279
    - 1.021
  - - 4.068
    - 1.157
  - - 4.196
    - 1.373
  - - 3.973
    - 1.258
  - - 3.85
    - 1.476
  - - 3.838
    - 1.226
  - - 3.587
    - 1.229
  - - 3.798
    - 1.093
  - - 3.67
    - 0.877
  - - 3.893
    - 0.992
  - - 4.016
    - 0.774
  - - 4.028
    - 1.024
  motion:
    waypoints:
      points:
      - - 2.56
        - 1.566
      - - 3.677
        - 2.99
      speed: 0.378
    rotation_rate: -0.256
  name: room0_0
- ellipse:
    center:
    - 2.679
    - 2.753
    axes:
    - 0.671
    - 0.638
    angle: 2.001
  name: room0_1
- polygon:
  - - 8.702
    - 3.856
  - - 7.583
    - 4.359
  - - 7.456
    - 4.075
  - - 8.291
    - 3.699
  - - 7.881
    - 2.788
  - - 8.164
    - 2.66
  reference:
  - 8.15
  - 3.625
  motion:
    sinusoidal:
      amplitude:
      - -0.183
      - -0.121
      period: 6.909
    rotation_rate: -0.194
  name: room1_0
- circle:
    center:
    - 8.705
    - 3.247
    radius: 0.692
  name: room1_1
- circle:
    center:
    - 9.329
    - 0.96
    radius: 0.503
  motion:
    sinusoidal:
      amplitude:
      - -0.172
      - -0.194
      period: 6.08
  name: room1_2
- polygon:
  - - 14.031
    - 3.329
  - - 14.755
    - 3.789
  - - 14.347
    - 4.104
  reference:
  - 14.24
  - 3.668
  name: room2_0
