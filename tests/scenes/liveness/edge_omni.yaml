name: edge_omni
description: "Tunnel-edge deadlock: an omnidirectional robot 20 mm from a single static circle, the goal along its side."
dt: 0.2
duration: 15
goal: [1.27, 4.0]
robot: {model: omnidirectional, radius: 0.25, state: [1.27, 0.0]}
controller: {R: [10, 10]}
obstacles:
  - circle: {center: [0, 0], radius: 1.0}
