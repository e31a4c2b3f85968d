# Global versus local: a ball the plan never saw crosses the arm's workspace while the arm
# moves. Global tracks its plan and is hit; hybrid keeps its distance through the null space.
name: crossing
description: "An unknown ball crosses the workspace while the arm moves: global tracks its plan and is hit; local and hybrid keep their distance, the avoidance outrunning the ball's approach."
robot:
  urdf: ../../models/urdf/panda.urdf
  start: [0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
goal:
  joints: [-0.7, 0.3, 0, -1.9, 0, 2.2, 0.8]
  axes: [x, y, z]
  tolerance: {position: 0.01, orientation: 0.05}
control: {time_limit: 14}
world:
  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.3]}
  obstacles:
    - {name: table, shape: box, size: [0.5, 1.4, 0.04], pose: {xyz: [0.62, 0, 0.1]}}
    - name: ball
      shape: sphere
      radius: 0.05
      known: false
      motion:
        - {t: 0.0, xyz: [0.25, -0.6, 0.75]}
        - {t: 2.0, xyz: [0.25, 0.0, 0.68]}
        - {t: 5.0, xyz: [0.25, 0.6, 0.75]}
