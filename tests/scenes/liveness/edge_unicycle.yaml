name: edge_unicycle
description: "Tunnel-edge deadlock: a unicycle 10 mm from a circle, heading along its side towards the goal."
dt: 0.2
duration: 15
goal: [1.26, 4.0]
robot: {model: unicycle, radius: 0.25, state: [1.26, 0.0, 1.5707963267948966]}
obstacles:
  - circle: {center: [0, 0], radius: 1.0}
