name: static_rho
description: "Fig. 3a: robot squeezed between the U and the ellipse, so P0 is only part of the ball B(p, rho)."
dt: 0.2
duration: 30
goal: [2, 2]
robot: {model: unicycle, radius: 0.25, state: [3.0, -0.45]}
bounds: [[-2, -3], [6, 6]]
obstacles:
  - polygon: [[0, 0], [1, 0], [1, 3], [0, 3]]
    name: u_left
  - polygon: [[1, 0], [3, 0], [3, 1], [1, 1]]
    name: u_bottom
  - polygon: [[3, 0], [4, 0], [4, 3], [3, 3]]
    name: u_right
  - circle: {center: [-0.5, 3.7], radius: 1}
    name: circle
  - ellipse: {center: [4, -1], axes: [0.5, 1.5], angle: 0}
    name: ellipse
