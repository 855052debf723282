name: bicycle_door_jamb
description: 'A car crossing a building to a goal two rooms away (random_scene(rooms, bicycle, 209));
  fallback worlds, the route waypoint as the field''s goal.  Entering the doorway at an angle it comes
  closer than rho to the jamb, r0 lies on the jamb''s rounded end inside the route''s offset, and the
  kept route''s next corner is hidden from there: its visible stub (2-6 cm) was the waypoint, the path
  ended at the robot and the car stood in the doorway for good.'
dt: 0.2
duration: 35
goal: [0.921, 4.625]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [7.613, 7.056, -2.65, 0]
bounds:
- [-1, -1]
- [11.541, 9.3]
controller: {}
obstacles:
- polygon:
  - [0.1, -0.1]
  - [0.1, 8.4]
  - [-0.1, 8.4]
  - [-0.1, -0.1]
  name: wall_v0_0
- polygon:
  - [5.268, -0.1]
  - [5.268, 5.353]
  - [5.068, 5.353]
  - [5.068, -0.1]
  name: wall_v1_0
- polygon:
  - [5.268, 6.052]
  - [5.268, 8.4]
  - [5.068, 8.4]
  - [5.068, 6.052]
  name: wall_v1_1
- polygon:
  - [10.641, -0.1]
  - [10.641, 8.4]
  - [10.441, 8.4]
  - [10.441, -0.1]
  name: wall_v2_0
- polygon:
  - [-0.1, -0.1]
  - [10.641, -0.1]
  - [10.641, 0.1]
  - [-0.1, 0.1]
  name: wall_h0_0
- polygon:
  - [-0.1, 3.922]
  - [3.329, 3.922]
  - [3.329, 4.122]
  - [-0.1, 4.122]
  name: wall_h1_0
- polygon:
  - [4.688, 3.922]
  - [6.755, 3.922]
  - [6.755, 4.122]
  - [4.688, 4.122]
  name: wall_h1_1
- polygon:
  - [7.397, 3.922]
  - [10.641, 3.922]
  - [10.641, 4.122]
  - [7.397, 4.122]
  name: wall_h1_2
- polygon:
  - [-0.1, 8.2]
  - [10.641, 8.2]
  - [10.641, 8.4]
  - [-0.1, 8.4]
  name: wall_h2_0
- circle:
    center: [1.64, 2.445]
    radius: 0.509
  name: room0_0
- polygon:
  - [2.808, 7.82]
  - [1.934, 6.799]
  - [3.048, 5.846]
  - [3.188, 6.009]
  - [2.237, 6.823]
  - [2.831, 7.518]
  - [3.782, 6.704]
  - [3.922, 6.867]
  reference: [2.928, 6.833]
  name: room2_0
- polygon:
  - [3.256, 6.187]
  - [3.383, 6.472]
  - [3.691, 6.421]
  - [3.46, 6.63]
  - [3.604, 6.907]
  - [3.333, 6.752]
  - [3.115, 6.975]
  - [3.179, 6.669]
  - [2.899, 6.53]
  - [3.21, 6.496]
  reference: [3.313, 6.604]
  name: room2_1
- ellipse:
    center: [9.529, 6.787]
    axes: [0.495, 0.468]
    angle: 2.298
  motion:
    waypoints:
      points:
      - [7.329, 6.579]
      - [9.118, 5.125]
      speed: 0.481
  name: room3_0
- circle:
    center: [9.087, 6.862]
    radius: 0.404
  name: room3_1
