name: corner_trap
description: "Goal behind a wall: two 4 x 4 m rooms (closed building, walls joined: no admissible kernel, fallback world); a 1.5 m doorway at the top of the dividing wall; start and goal low in either room, the straight line through the wall."
dt: 0.2
duration: 30
goal: [6.0, 1.0]
robot: {model: unicycle, radius: 0.25, state: [2.0, 1.0, 0.0]}
obstacles:
  - {polygon: [[-0.1, -0.1], [8.1, -0.1], [8.1, 0.1], [-0.1, 0.1]], name: wall_bottom}
  - {polygon: [[-0.1, 3.9], [8.1, 3.9], [8.1, 4.1], [-0.1, 4.1]], name: wall_top}
  - {polygon: [[-0.1, -0.1], [0.1, -0.1], [0.1, 4.1], [-0.1, 4.1]], name: wall_left}
  - {polygon: [[7.9, -0.1], [8.1, -0.1], [8.1, 4.1], [7.9, 4.1]], name: wall_right}
  - {polygon: [[3.9, -0.1], [4.1, -0.1], [4.1, 2.3], [3.9, 2.3]], name: wall_middle}
