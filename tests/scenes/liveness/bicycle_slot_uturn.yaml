name: bicycle_slot_uturn
description: 'Multi-point turn of 130 degrees in a slot 12 cm from either wall (after the
  robot-radius dilation, rho = 0.075); after the turn the car stands 0.5 rad off the slot axis and
  the MPC creeps: a second turn (entered at 0.3 rad when creeping) straightens it. Before, legs ended
  a step early (whole lookahead clear) and the car stayed in the slot.
  (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'', 1701), campaign 92445aa)'
dt: 0.2
duration: 40
goal: [7.941, 3.065]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-0.196, -0.389, -2.964, 0]
bounds:
- [-2.906, -5.139]
- [8.941, 9.236]
controller: {}
obstacles:
- polygon:
  - [0.492, 0.162]
  - [-0.704, -2.247]
  - [-0.166, -2.514]
  - [1.029, -0.105]
  name: slot_left
- polygon:
  - [-0.711, 0.758]
  - [-1.906, -1.65]
  - [-1.369, -1.917]
  - [-0.173, 0.492]
  name: slot_right
- polygon:
  - [7.926, -4.022]
  - [5.172, 2.467]
  - [4.896, 2.35]
  - [7.65, -4.139]
  name: wall0_0
- polygon:
  - [4.844, 3.24]
  - [2.723, 8.236]
  - [2.447, 8.118]
  - [4.568, 3.122]
  name: wall0_1
