name: narrow_gap
description: "Robot starts in a 0.7 m slot (robot diameter 0.5 m): rho must shrink from 0.3 to below 0.1."
dt: 0.2
duration: 20
goal: [7, 0]
robot: {model: unicycle, radius: 0.25, state: [2.3, 0]}
bounds: [[0, -3], [8, 3]]
obstacles:
  - polygon: [[2, 0.35], [5, 0.35], [5, 2.5], [2, 2.5]]
    name: upper_block
  - polygon: [[2, -2.5], [5, -2.5], [5, -0.35], [2, -0.35]]
    name: lower_block
