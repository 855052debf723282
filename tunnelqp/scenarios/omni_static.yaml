name: omni_static
description: "The static scene (Fig. 3) driven by an omnidirectional robot."
dt: 0.2
duration: 30
goal: [2, 2]
robot: {model: omnidirectional, radius: 0.25, state: [0, -2], vmax: 1.0}
bounds: [[-2, -3], [6, 6]]
controller: {R: [10, 10]}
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
