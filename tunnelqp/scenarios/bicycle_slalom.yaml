name: bicycle_slalom
description: "A kinematic bicycle (car-like: no turning on the spot, reverses at up to 0.5 m/s) weaves between static circles and a rotating bar."
# Reverse is part of the model on purpose: a car without it that overshoots the goal can
# never come back inside the tunnel around it (turning radius 0.73 m > tunnel radius).
dt: 0.2
duration: 40
goal: [14, 0]
robot: {model: bicycle, radius: 0.25, state: [0, 0], wheelbase: 0.5, v: [-0.5, 1.5], steering_rate: [-1.0, 1.0], max_steering: 0.6}
bounds: [[-1, -4], [15, 4]]
obstacles:
  - circle: {center: [3, 0.4], radius: 0.6}
  - circle: {center: [6.5, -0.5], radius: 0.7}
  - circle: {center: [10, 0.6], radius: 0.6}
  - polygon: [[11.8, -1.6], [12.2, -1.6], [12.2, -0.6], [11.8, -0.6]]
    name: rotating_bar
    motion: {rotation_rate: 0.3}
