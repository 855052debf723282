name: bicycle_goal_capture
description: 'Goal approach: the car''s MPC stops 0.1-0.2 m beside the goal, inside the turning circle;
  the multi-point turn''s 10 cm legs passed 5-9 cm beside it and the turn ended facing it within 0.2 rad
  (a 6 cm miss at 0.3 m), for the last 11 s of the run. (tunnelqp.scenes.random_scene(''clutter'', ''bicycle'',
  542))'
dt: 0.2
duration: 35.0
goal: [7.093, 1.566]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.959, 0.792, 0.177, 0.0]
bounds:
- [-0.041, -0.981]
- [8.452, 4.561]
controller: {}
obstacles:
- polygon:
  - [4.953, 3.561]
  - [4.832, 2.429]
  - [6.053, 2.299]
  - [6.074, 2.498]
  - [5.052, 2.606]
  - [5.13, 3.342]
  - [6.152, 3.233]
  - [6.173, 3.431]
  reference: [5.503, 2.93]
  name: static0
- polygon:
  - [4.182, 0.613]
  - [3.876, 1.185]
  - [3.775, 1.131]
  - [4.026, 0.66]
  - [3.427, 0.34]
  - [3.481, 0.239]
  reference: [3.846, 0.679]
  name: static1
- polygon:
  - [6.498, 1.808]
  - [4.627, 0.695]
  - [4.812, 0.385]
  - [6.372, 1.313]
  - [7.142, 0.019]
  - [7.452, 0.203]
  reference: [6.193, 0.902]
  name: static2
