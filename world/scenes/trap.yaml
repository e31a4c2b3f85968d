# Global versus local: a U-shaped obstacle opens toward the start, with the goal behind it.
# The straight task-space line of `local` runs into the U's bottom: the avoidance cannot move
# the end-effector off its line, so the tracking task yields and the arm is held off the U,
# stalled short of the goal, without colliding. Hybrid follows a plan that goes over the U.
name: trap
description: "A known U-shaped obstacle opens toward the start with the goal behind it: local's straight line runs into the U's bottom and is held off it, short of the goal, without colliding; the plan goes over the U."
robot:
  urdf: ../../models/urdf/panda.urdf
  start: [0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
goal:
  joints: [-0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
  axes: [x, y, z]
  tolerance: {position: 0.01, orientation: 0.05}
world:
  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.3]}
  obstacles:
    - {name: u_bottom, shape: box, size: [0.4, 0.02, 0.3], pose: {xyz: [0.5, 0.0, 0.35]}}
    - {name: u_near_side, shape: box, size: [0.02, 0.18, 0.3], pose: {xyz: [0.28, 0.1, 0.35]}}
    - {name: u_far_side, shape: box, size: [0.02, 0.18, 0.3], pose: {xyz: [0.69, 0.1, 0.35]}}
