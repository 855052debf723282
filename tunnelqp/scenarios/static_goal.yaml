name: static_goal
description: "Fig. 3d: goal deep inside the U, approached from the upper right; the cluster is adjusted to leave it free."
dt: 0.2
duration: 30
goal: [2, 1.8]
robot: {model: unicycle, radius: 0.25, state: [5.5, 4.5]}
bounds: [[-2, -3], [6.5, 6]]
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
