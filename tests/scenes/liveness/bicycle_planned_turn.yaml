name: bicycle_planned_turn
description: 'A car between three obstacles of clutter/bicycle/1382 (c6000 miss), 1.2 rad off
  a path that bends round an obstacle just ahead of it: the turn''s legs, each taking the sense of
  a chord that swings with the car, took 101 of the 175 steps on f1aff56 and the car timed out
  1.8 m from the goal. The searched manoeuvre (mechanism 40) turns it onto the path''s way in
  three plans of 9-16 steps, and the car arrives at 17.8 s.'
dt: 0.2
duration: 35
goal: [6.364, -3.957]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.95, -0.937, -1.184, 0]
bounds:
- [-0.59, -7.446]
- [7.364, 3.196]
controller: {}
obstacles:
- polygon:
  - [3.803, -0.509]
  - [3.575, -0.508]
  - [3.661, -0.297]
  - [3.499, -0.458]
  - [3.41, -0.248]
  - [3.409, -0.476]
  - [3.198, -0.39]
  - [3.359, -0.552]
  - [3.149, -0.64]
  - [3.377, -0.641]
  - [3.291, -0.853]
  - [3.453, -0.692]
  - [3.542, -0.902]
  - [3.542, -0.674]
  - [3.754, -0.76]
  - [3.593, -0.598]
  reference: [3.476, -0.575]
  name: static0
- polygon:
  - [6.075, -6.446]
  - [6.276, -6.068]
  - [6.338, -5.884]
  - [6.069, -5.56]
  - [5.188, -5.412]
  - [4.996, -5.735]
  - [5.18, -6.247]
  reference: [5.678, -5.858]
  name: static1
- circle:
    center: [1.535, 1.071]
    radius: 1.124
  name: static2
- polygon:
  - [1.315, -4.337]
  - [3.532, -3.595]
  - [2.782, -1.355]
  - [2.485, -1.454]
  - [3.136, -3.397]
  - [1.512, -3.941]
  - [0.861, -1.998]
  - [0.565, -2.097]
  reference: [2.048, -2.846]
  name: static3
meta:
  generator: tunnelqp.scenes
  family: clutter
  robot: bicycle
  seed: 1382
  knobs:
    n_obstacles: [3, 20]
    size: [0.3, 1.2]
    distance: [6.0, 12.0]
    spread: 2.5
    shapes: [circle, ellipse, convex, u, l, star]
    margin: 0.1
    heading_noise: 0.7853981633974483
    speed: 0.4
    slack: 15.0
  reachable: true
  shortest_path_length: 6.432478
  obstacles: 4
