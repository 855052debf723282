name: goal_in_gap
description: "A goal in a gap narrower than 2 rho (after rooms/unicycle/2082): the goal lies between a wall and a circle 0.67 m apart (0.17 m after the robot-radius dilation), 0.12 m and 0.17 m from them; at rho0 = 0.3 the gap is closed in F^rho and r^g is projected 0.39 m out of it, beyond the reach of the tunnel about r^g (e_max <= 0.27 m). Before the goal-reach clearance rule the unicycle, coming along the wall, arrived at the tunnel edge, stood within rho of the wall, was moved away by the escape and came back, for the rest of the run (at about (3.29, 0.79))."
dt: 0.2
duration: 25
goal: [2.79, 0.522]
robot:
  model: unicycle
  radius: 0.25
  v: [0, 1.5]
  omega: [-1.5, 1.5]
  state: [6.5, 0.8, 3.1416]
controller: {}
obstacles:
  - {polygon: [[-0.1, -0.1], [9.0, -0.1], [9.0, 0.1], [-0.1, 0.1]], name: wall}
  - {circle: {center: [2.405, 1.089], radius: 0.316}, name: circle}
