name: bicycle_slot_across
description: 'Multi-point turn in a slot barely wider than the car: a bicycle stands across a
  slot (22 cm from either wall after the robot-radius dilation, rho = 0.15) and must turn 100 degrees
  to leave it; keeping rho from the walls left turn legs of 2.5 cm and it never got out.
  (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'', 1506), campaign 92445aa)'
dt: 0.2
duration: 40
goal: [8.371, 2.565]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-0.837, 0.86, 2.33, 0]
bounds:
- [-4.077, -3.016]
- [9.371, 8.128]
controller: {}
obstacles:
- polygon:
  - [-0.006, 0.796]
  - [-2.291, -0.546]
  - [-1.987, -1.063]
  - [0.298, 0.279]
  name: slot_left
- polygon:
  - [-0.792, 2.134]
  - [-3.077, 0.792]
  - [-2.773, 0.275]
  - [-0.488, 1.617]
  name: slot_right
- polygon:
  - [5.539, -1.961]
  - [4.908, 1.446]
  - [4.613, 1.392]
  - [5.244, -2.016]
  name: wall0_0
- polygon:
  - [4.786, 2.109]
  - [3.856, 7.128]
  - [3.561, 7.074]
  - [4.491, 2.054]
  name: wall0_1
