name: bicycle_cold_start
description: "Blind at standstill, car-like: a bicycle (no reverse) standing at 90 degrees to a free way; the MPC at v = 0 sees no gain in moving."
dt: 0.2
duration: 20
goal: [5.0, 0.0]
robot: {model: bicycle, radius: 0.25, state: [0.0, 0.0, 1.5707, 0.0], wheelbase: 0.5}
obstacles:
  - circle: {center: [2.5, 3.0], radius: 0.5}
