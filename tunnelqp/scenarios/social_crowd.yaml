name: social_crowd
description: "Fourteen pedestrians of the social force model (Helbing & Molnar 1995) walk to and fro in a 7 m wide hall, reacting to each other, the walls and the robot; no Assumption-2 holds."
dt: 0.2
duration: 40
holds: false
goal: [13, 0]
robot: {model: unicycle, radius: 0.25, state: [0, 0]}
bounds: [[-1.5, -4], [14.5, 4]]
# pendulum walkers: each walks to its goal at its desired speed, then back to its start
obstacles:
  - polygon: [[-1.5, 3.5], [14.5, 3.5], [14.5, 4.0], [-1.5, 4.0]]
    name: north_wall
  - polygon: [[-1.5, -4.0], [14.5, -4.0], [14.5, -3.5], [-1.5, -3.5]]
    name: south_wall
  - circle: {center: [11.0, 0.4], radius: 0.25}
    motion: {social_force: {goal: [1.0, 0.6], speed: 1.2}}
    name: ped0
  - circle: {center: [12.0, -1.2], radius: 0.25}
    motion: {social_force: {goal: [2.0, -1.0], speed: 1.35}}
    name: ped1
  - circle: {center: [9.5, 2.0], radius: 0.25}
    motion: {social_force: {goal: [0.5, 1.8], speed: 1.1}}
    name: ped2
  - circle: {center: [3.0, 1.2], radius: 0.25}
    motion: {social_force: {goal: [12.0, 1.0], speed: 1.3}}
    name: ped3
  - circle: {center: [2.5, -2.0], radius: 0.25}
    motion: {social_force: {goal: [12.5, -2.2], speed: 1.45}}
    name: ped4
  - circle: {center: [5.0, 3.0], radius: 0.25}
    motion: {social_force: {goal: [5.5, -3.0], speed: 1.0}}
    name: ped5
  - circle: {center: [8.0, -3.0], radius: 0.25}
    motion: {social_force: {goal: [7.5, 3.0], speed: 1.2}}
    name: ped6
  - circle: {center: [6.5, 0.0], radius: 0.25}
    motion: {social_force: {goal: [-0.5, -0.2], speed: 0.9}}
    name: ped7
  - circle: {center: [13.5, 2.6], radius: 0.25}
    motion: {social_force: {goal: [3.5, 2.8], speed: 1.4}}
    name: ped8
  - circle: {center: [10.0, -2.6], radius: 0.25}
    motion: {social_force: {goal: [0.0, -2.8], speed: 1.25}}
    name: ped9
  - circle: {center: [4.0, -0.6], radius: 0.25}
    motion: {social_force: {goal: [13.5, -0.4], speed: 1.15}}
    name: ped10
  - circle: {center: [10.5, 3.0], radius: 0.25}
    motion: {social_force: {goal: [10.0, -3.0], speed: 1.05}}
    name: ped11
  - circle: {center: [1.5, 2.6], radius: 0.25}
    motion: {social_force: {goal: [1.0, -2.6], speed: 1.1}}
    name: ped12
  - circle: {center: [7.0, 1.6], radius: 0.25}
    motion: {social_force: {goal: [13.0, 1.4], speed: 1.3}}
    name: ped13
