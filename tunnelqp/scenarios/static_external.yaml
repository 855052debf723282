name: static_external
description: "Fig. 3c: as static_hull plus a small circle above the U that the cluster's convex hull would meet."
dt: 0.2
duration: 30
goal: [2, 5.5]
robot: {model: unicycle, radius: 0.25, state: [0, -2]}
bounds: [[-2, -3], [6, 6.5]]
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
  # outside the cluster even after dilation by radius + rho0 (gaps > 2 * 0.55), inside its hull
  - circle: {center: [2.7, 4.6], radius: 0.15}
    name: external
