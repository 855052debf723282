name: bicycle_slot_turn
description: 'Multi-point turn: a bicycle (reverse to -0.5 m/s) leaves a 1.24 m slot whose way out turns
  70 degrees off its heading; the tunnel is narrower than its turning circle (0.73 m), so forward moves
  alone creep back and forth at the slot''s end. (tunnelqp.scenes.random_scene(''narrow'', ''bicycle'',
  26))'
dt: 0.2
duration: 45
goal: [4.929, 8.359]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [-0.017, -0.531, 1.404, 0]
bounds:
- [-3.105, -3.231]
- [7.825, 9.359]
controller: {}
obstacles:
- polygon:
  - [-1.572, -0.553]
  - [0.906, 0.568]
  - [0.659, 1.115]
  - [-1.819, -0.006]
  name: slot_left
- polygon:
  - [-0.813, -2.231]
  - [1.665, -1.11]
  - [1.418, -0.563]
  - [-1.06, -1.684]
  name: slot_right
- polygon:
  - [6.825, 3.332]
  - [4.488, 4.632]
  - [4.342, 4.37]
  - [6.679, 3.069]
  name: wall0_0
- polygon:
  - [3.555, 5.151]
  - [-1.959, 8.219]
  - [-2.105, 7.956]
  - [3.409, 4.889]
  name: wall0_1
