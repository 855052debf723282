name: bicycle_goal_on_line
description: 'A car 6 cm from its goal (just outside the 5 cm arrival radius), the goal 0.8 rad off its
  heading but 4.3 cm from its heading line: a straight creep reaches it.  The multi-point turn started
  there (''facing away'' by more than 0.6 rad) and its first leg (at least 0.15 m) drove the car past
  the goal; it took 13.6 s to come back (the near-goal loops of rooms/bicycle/239 and 464).'
dt: 0.2
duration: 5
goal: [3.0, 2.0]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [2.9728, 1.9465, 0.3, 0.0]
bounds:
- [0, 0]
- [6, 4]
controller: {}
obstacles:
- polygon:
  - [0, 3.5]
  - [6, 3.5]
  - [6, 3.7]
  - [0, 3.7]
  name: wall
