# Bring your own robot: the real Franka Panda arm description (robots/real/panda_arm.urdf) with
# its collision meshes as convex hulls (the concave base as two) and the self-collision pairs its
# sampled SRDF leaves out. The surprise scene's task: an unknown box sits where the plan's elbow
# passes. Expected outcomes: docs/examples.md.
name: panda-meshes
description: "The real Panda URDF with its collision meshes: an unknown box where the plan's elbow passes; global collides, hybrid moves the elbow's hull out of the way."
robot:
  urdf: ../../robots/real/panda_arm.urdf
  srdf: ../../robots/real/panda_arm.srdf
  tip: panda_link8
  start: [0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
goal:
  joints: [-0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
  axes: [x, y, z]
  tolerance: {position: 0.01, orientation: 0.05}
world:
  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.3]}
  obstacles:
    - {name: table, shape: box, size: [0.5, 1.4, 0.04], pose: {xyz: [0.62, 0, 0.1]}}
    - {name: surprise_box, shape: box, size: [0.1, 0.08, 0.1], pose: {xyz: [0.26, 0, 0.73]}, known: false}
