# Global versus local: known clutter. The goal is between two shelf boards; the plan finds a
# way in, the straight line of `local` may not.
name: shelf
description: "Known clutter, the goal between two shelf boards: the plan finds a way in, the straight line of local may not."
robot:
  urdf: ../../models/urdf/panda.urdf
  start: [0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
goal:
  pose: {xyz: [0.55, -0.05, 0.40], rpy: [3.14159, 0, 0]}
  axes: [x, y, z]
  tolerance: {position: 0.01, orientation: 0.05}
world:
  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.3]}
  obstacles:
    - {name: board_low, shape: box, size: [0.3, 0.6, 0.02], pose: {xyz: [0.6, -0.1, 0.22]}}
    - {name: board_high, shape: box, size: [0.3, 0.6, 0.02], pose: {xyz: [0.6, -0.1, 0.62]}}
    - {name: back, shape: box, size: [0.02, 0.6, 0.42], pose: {xyz: [0.76, -0.1, 0.42]}}
    - {name: side, shape: box, size: [0.3, 0.02, 0.42], pose: {xyz: [0.6, 0.21, 0.42]}}
