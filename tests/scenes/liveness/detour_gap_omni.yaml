name: detour_gap_omni
description: "A wall across the way with a 0.8 m gap (0.3 m after the robot-radius dilation): closed in F^rho at rho0 = 0.3 and at 0.15, open at 0.075. Algorithm 1 keeps rho0 (the robot is in the open), so the star world goes round the 10 m wall; the detour rule lowers rho to 0.075 and the robot takes the gap."
dt: 0.2
duration: 40
goal: [7.0, 0.3]
robot:
  model: omnidirectional
  radius: 0.25
  vmax: 1
  state: [0.0, -0.2]
controller: {}
obstacles:
- polygon:
  - [3.35, -5.0]
  - [3.65, -5.0]
  - [3.65, -0.4]
  - [3.35, -0.4]
  name: wall_lower
- polygon:
  - [3.35, 0.4]
  - [3.65, 0.4]
  - [3.65, 5.0]
  - [3.35, 5.0]
  name: wall_upper
