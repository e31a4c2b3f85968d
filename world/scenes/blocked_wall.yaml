# Replanning: an unknown wall closes the planned corridor. The plan swings the hand from one
# side of the table to the other at table height; a wall the plan never saw stands across that
# way. hybrid can only bend the arm around it in the null space, and the hand's own path runs
# into the wall: it ends in a protective stop (or stalls). replan perceives the wall, brakes,
# plans over it from where it stands, and reaches the goal. Expected outcomes: docs/examples.md.
name: blocked-wall
description: "An unknown wall closes the planned corridor: hybrid stops in front of it; replan perceives it, brakes, plans over it and reaches the goal."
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
    - {name: table, shape: box, size: [0.5, 1.4, 0.04], pose: {xyz: [0.62, 0, 0.1]}}
    - {name: wall, shape: box, size: [0.5, 0.04, 0.48], pose: {xyz: [0.7, 0, 0.36]}, known: false}
