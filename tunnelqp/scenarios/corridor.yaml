name: corridor
description: "Paper Fig. 4-5: two corridors; a circle (1.85 m/s) blocks the lower one, the robot turns back and takes the upper."
dt: 0.2
duration: 30
goal: [0.5, 5.5]
robot: {model: unicycle, radius: 0.25, state: [9.0, 4.0], v: [0.0, 1.5], omega: [-1.5, 1.5]}
bounds: [[0, 2], [10, 9]]
controller: {rho0: 0.3, gamma: 0.5, N: 5, cs: 500, ce: 100, R: [250, 2.5], degree: 10}
obstacles:
  - polygon: [[2, 5], [8, 5], [8, 6], [2, 6]]
    name: middle_wall
  - polygon: [[2, 2], [8, 2], [8, 3], [2, 3]]
    name: lower_wall
  - polygon: [[2, 8], [8, 8], [8, 9], [2, 9]]
    name: upper_wall
  # moves along the lower corridor's centre line from (-2, 4) to (10, 4) over 6.5 s (12/6.5 = 1.846 m/s)
  - circle: {center: [-2, 4], radius: 1.1}
    motion: {interval: [[6.5, [10, 4]]]}
    name: blocker
