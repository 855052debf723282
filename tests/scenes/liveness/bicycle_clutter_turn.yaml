name: bicycle_clutter_turn
description: 'Multi-point turn in clutter: a bicycle that faces the way at 100 degrees between static
  obstacles dithers forward and back for good. (tunnelqp.scenes.random_scene(''clutter'', ''bicycle'',
  17))'
dt: 0.2
duration: 45
goal: [-6.986, -3.592]
robot:
  model: bicycle
  radius: 0.25
  wheelbase: 0.5
  v: [-0.5, 1.5]
  steering_rate: [-1, 1]
  max_steering: 0.6
  state: [0.69, -0.678, 3.057, 0]
bounds:
- [-8.168, -6.046]
- [2.256, 2.128]
controller: {}
obstacles:
- polygon:
  - [-2.801, -2.781]
  - [-1.5, -1.938]
  - [-2.355, -1.523]
  reference: [-2.332, -2.421]
  name: static0
- circle:
    center: [-3.536, -2.867]
    radius: 0.306
  name: static1
- polygon:
  - [-0.782, 0.024]
  - [-0.438, 0.182]
  - [-0.783, 1.128]
  - [-1.559, 0.895]
  - [-1.544, 0.656]
  reference: [-0.979, 0.48]
  name: static2
- polygon:
  - [-4.113, -2.055]
  - [-5.177, -2.344]
  - [-4.89, -3.399]
  - [-4.705, -3.349]
  - [-4.942, -2.479]
  - [-4.248, -2.29]
  - [-4.012, -3.16]
  - [-3.827, -3.11]
  reference: [-4.502, -2.727]
  name: static3
- polygon:
  - [1.256, -2.91]
  - [0.908, -2.383]
  - [0.422, -2.705]
  - [0.47, -2.778]
  - [0.884, -2.504]
  - [1.136, -2.885]
  - [0.722, -3.159]
  - [0.77, -3.231]
  reference: [0.839, -2.807]
  name: static4
- circle:
    center: [-4.07, -2.757]
    radius: 0.944
  name: static5
- polygon:
  - [-5.678, -2.512]
  - [-5.622, -2.438]
  - [-5.833, -2.236]
  - [-6.265, -1.871]
  - [-6.354, -1.9]
  - [-6.737, -2.157]
  reference: [-6.358, -2.541]
  name: static6
- polygon:
  - [-2.233, -2.128]
  - [-3.44, -3.279]
  - [-2.197, -4.582]
  - [-1.98, -4.375]
  - [-3.016, -3.289]
  - [-2.243, -2.552]
  - [-1.207, -3.638]
  - [-0.99, -3.431]
  reference: [-2.215, -3.355]
  name: static7
- ellipse:
    center: [-1.05, -1.027]
    axes: [0.762, 0.386]
    angle: 1.129
  name: static8
- polygon:
  - [-3.891, -5.046]
  - [-3.651, -5.041]
  - [-3.054, -4.894]
  - [-2.806, -4.735]
  - [-3.967, -4.175]
  reference: [-3.511, -4.433]
  name: static9
- circle:
    center: [-6.494, -1.447]
    radius: 0.673
  name: static10
