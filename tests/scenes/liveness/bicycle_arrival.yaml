name: bicycle_arrival
description: 'Arrival of a car: a bicycle drives 4 m at up to 1.5 m/s to a goal 0.4 m to the side of its
  heading, past an obstacle; it must stop at the goal (overshoot along the approach at most the goal
  tolerance) and stay.'
dt: 0.2
duration: 20
goal: [4.0, 0.4]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.0, 0.0, 0.0, 0.0]
controller: {}
obstacles:
- polygon:
  - [1.8, -1.2]
  - [2.6, -1.2]
  - [2.6, -0.5]
  - [1.8, -0.5]
  name: box
