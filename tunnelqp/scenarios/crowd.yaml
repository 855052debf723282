name: crowd
description: "Ten moving circles (seeded layout) cross the straight line from start to goal."
dt: 0.2
duration: 40
goal: [12, 0]
robot: {model: unicycle, radius: 0.25, state: [0, 0]}
bounds: [[-1, -6], [13, 6]]
# layout drawn once with numpy.random.default_rng(20240611), then written out (sinusoidal ones
# moved next to the line so they sweep across it); displacement of a sinusoidal obstacle is
# amplitude * period / (2 pi) * sin(2 pi t / period)
obstacles:
  - circle: {center: [3.92, 4.5], radius: 0.42}
    motion: {velocity: [0.1, -0.33]}
  - circle: {center: [3.34, -3.97], radius: 0.4}
    motion: {velocity: [0.13, 0.44]}
  - circle: {center: [8.37, 2.72], radius: 0.46}
    motion: {velocity: [-0.02, -0.5]}
  - circle: {center: [6.96, -2.39], radius: 0.49}
    motion: {velocity: [0.04, 0.29]}
  - circle: {center: [9.42, 4.24], radius: 0.37}
    motion: {velocity: [0.12, -0.33]}
  - circle: {center: [4.71, -4.31], radius: 0.33}
    motion: {velocity: [-0.08, 0.39]}
  - circle: {center: [6.26, 0.9], radius: 0.31}
    motion: {sinusoidal: {amplitude: [0.0, -0.7], period: 11.2}}
  - circle: {center: [5.23, -0.9], radius: 0.46}
    motion: {sinusoidal: {amplitude: [0.0, 0.65], period: 12.1}}
  - circle: {center: [5.31, 2.0], radius: 0.31}
    motion: {sinusoidal: {amplitude: [0.0, -0.8], period: 12.2}}
  - circle: {center: [9.61, -0.8], radius: 0.33}
    motion: {sinusoidal: {amplitude: [0.0, 0.7], period: 8.6}}
