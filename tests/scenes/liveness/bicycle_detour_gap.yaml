name: bicycle_detour_gap
description: "A car before a wall across the way with a 1.0 m gap (0.5 m after the robot-radius dilation): closed in F^rho at rho0 = 0.3, open at 0.15 (the car's floor of the detour rule, rho0/2). Algorithm 1 keeps rho0 (the car is in the open), so the star world goes round the 10 m wall; the detour rule lowers rho to 0.15 and the car takes the gap."
dt: 0.2
duration: 40
goal: [7.0, 0.3]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.0, -0.2, 0.0, 0]
controller: {}
obstacles:
- polygon:
  - [3.35, -5.0]
  - [3.65, -5.0]
  - [3.65, -0.5]
  - [3.35, -0.5]
  name: wall_lower
- polygon:
  - [3.35, 0.5]
  - [3.65, 0.5]
  - [3.65, 5.0]
  - [3.35, 5.0]
  name: wall_upper
