name: below_rho_min
description: "Below rho_min: a unicycle 2 mm from a circle (rho_min = 4.7 mm), the goal behind it."
dt: 0.2
duration: 15
goal: [-2.75, 0.5]
robot: {model: unicycle, radius: 0.25, state: [1.252, 0.0, 0.0]}
obstacles:
  - circle: {center: [0, 0], radius: 1.0}
