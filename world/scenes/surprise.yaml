# Global versus local: an unknown box sits where the plan's elbow passes. The global strategy
# tracks the plan blindly and collides; hybrid tracks the plan's task-space path and moves the
# elbow out of the way in the null space. Expected outcomes: docs/examples.md.
name: surprise
description: "An unknown box sits where the plan's elbow passes: global tracks the plan blindly and collides; local and hybrid move the elbow out of the way in the null space."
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
    - {name: surprise_box, shape: box, size: [0.1, 0.08, 0.1], pose: {xyz: [0.22, 0, 0.70]}, known: false}
