name: arrival_unicycle
description: "Arrival: a unicycle with the paper's weights drives at speed straight into a free goal."
dt: 0.2
duration: 20
goal: [5.0, 0.0]
robot: {model: unicycle, radius: 0.25, state: [0.0, 0.0, 0.0]}
obstacles:
  - circle: {center: [2.5, 1.5], radius: 0.5}
