name: bicycle_goal_beside
description: 'Goal approach: a bicycle comes to rest 0.15 m beside its goal, inside its turning circle,
  among moving obstacles; without a manoeuvre it circles the goal or stands next to it. (tunnelqp.scenes.random_scene(''dynamic'',
  ''bicycle'', 5))'
dt: 0.2
duration: 40
goal: [-7.071, -0.126]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.61, 0.616, 2.537, 0]
bounds:
- [-9.646, -2.495]
- [2.61, 5.428]
controller: {}
obstacles:
- polygon:
  - [-2.841, 2.321]
  - [-2.622, 2.924]
  - [-2.958, 2.716]
  reference: [-2.655, 2.585]
  name: static0
- polygon:
  - [-2.422, 1.271]
  - [-2.545, 0.741]
  - [-3.081, 0.836]
  - [-2.743, 0.41]
  - [-3.151, 0.05]
  - [-2.607, 0.049]
  - [-2.581, -0.495]
  - [-2.241, -0.07]
  - [-1.799, -0.389]
  - [-1.919, 0.142]
  - [-1.395, 0.289]
  - [-1.884, 0.526]
  - [-1.672, 1.027]
  - [-2.163, 0.793]
  reference: [-2.3, 0.37]
  name: static1
- circle:
    center: [-6.734, 2.096]
    radius: 0.911
  name: static2
- polygon:
  - [-6.864, 0.225]
  - [-6.523, 0.903]
  - [-6.025, 0.331]
  - [-6.263, 1.052]
  - [-5.506, 1]
  - [-6.184, 1.341]
  - [-5.612, 1.84]
  - [-6.332, 1.602]
  - [-6.281, 2.359]
  - [-6.622, 1.681]
  - [-7.121, 2.253]
  - [-6.883, 1.532]
  - [-7.639, 1.584]
  - [-6.962, 1.243]
  - [-7.533, 0.744]
  - [-6.813, 0.982]
  reference: [-6.573, 1.292]
  name: static3
- polygon:
  - [-0.471, 1.746]
  - [-1.26, 3.428]
  - [-3.142, 2.545]
  - [-3.03, 2.305]
  - [-1.387, 3.075]
  - [-0.823, 1.874]
  - [-2.466, 1.103]
  - [-2.354, 0.863]
  reference: [-1.807, 2.146]
  name: static4
- polygon:
  - [-0.73, 3.029]
  - [-0.878, 3.127]
  - [-0.749, 3.249]
  - [-0.923, 3.214]
  - [-0.918, 3.391]
  - [-1.016, 3.243]
  - [-1.138, 3.372]
  - [-1.103, 3.198]
  - [-1.28, 3.203]
  - [-1.132, 3.105]
  - [-1.261, 2.983]
  - [-1.087, 3.018]
  - [-1.092, 2.841]
  - [-0.994, 2.989]
  - [-0.872, 2.86]
  - [-0.907, 3.034]
  motion:
    velocity: [-0.24, -0.306]
  name: moving0
- circle:
    center: [-3.843, 1.491]
    radius: 0.298
  motion:
    interval:
    - - 3.62
      - [-5.241, -0.825]
    - - 8.267
      - [-3.05, 1.659]
  name: moving1
- ellipse:
    center: [-2.016, -1.137]
    axes: [0.696, 0.562]
    angle: 2.541
  motion:
    interval:
    - - 0.5
      - [-2.137, -1.146]
    - - 3.609
      - [-5.027, -0.494]
  name: moving2
