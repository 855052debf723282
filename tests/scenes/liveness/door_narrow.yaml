name: door_narrow
description: "A doorway narrower than 2 rho: a 4 x 4 m room closed by 0.2 m walls with a 0.65 m doorway (0.15 m after the robot-radius dilation, closed in F^rho at rho0 = 0.3); the goal outside, in line with the doorway."
dt: 0.2
duration: 25
goal: [6.5, 2.0]
robot: {model: omnidirectional, radius: 0.25, vmax: 1, state: [1.0, 2.0]}
controller: {R: [10, 10]}
obstacles:
  - {polygon: [[-0.1, -0.1], [4.1, -0.1], [4.1, 0.1], [-0.1, 0.1]], name: wall_bottom}
  - {polygon: [[-0.1, 3.9], [4.1, 3.9], [4.1, 4.1], [-0.1, 4.1]], name: wall_top}
  - {polygon: [[-0.1, -0.1], [0.1, -0.1], [0.1, 4.1], [-0.1, 4.1]], name: wall_left}
  - {polygon: [[3.9, -0.1], [4.1, -0.1], [4.1, 1.675], [3.9, 1.675]], name: wall_right_low}
  - {polygon: [[3.9, 2.325], [4.1, 2.325], [4.1, 4.1], [3.9, 4.1]], name: wall_right_high}
