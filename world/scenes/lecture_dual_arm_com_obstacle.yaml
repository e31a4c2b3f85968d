# The lecture's "stability and obstacle avoidance" on the dual-arm torso (a tree: 2 torso joints,
# two 4-joint arms). The left hand holds its place; a ball the robot did not know of comes in
# from the side at the right forearm, stays a second and leaves. Two tasks compete for the spare joints:
# the centre of mass (world x and y, held where it starts) and the avoidance; the hand comes
# last. This file puts stability first (the COM task at priority 0, the avoidance at 1): the
# right arm gets out of the way only as far as the COM allows. Swap the two priorities for
# obstacle first: the arm and the torso yield freely and the COM moves.
# Expected outcome and measured numbers: docs/examples.md.
name: lecture-dual-arm-com-obstacle
robot:
  urdf: ../../models/urdf/dual_arm.urdf
  tip: left_tip
  start: [0, 0, 0.3, 0, 0.9, 0.3, 0.3, 0, 0.9, 0.3]
goal:
  pose: {xyz: [0.546, 0.25, 0.709]}   # where the left hand starts: hold it
  axes: [x, y, z]
  tolerance: {position: 0.01}
control:
  strategy: local
  controller: kinematic
  avoidance: exact
  avoidance_priority: 1
  tracking_priority: 2               # the hand holds its place with what is left
  time_limit: 8
  tasks:
    - {kind: com, axes: [x, y], priority: 0, gain: 5, tolerance: 0.01}   # stability first
world:
  bounds: {min: [-1.2, -1.2, 0], max: [1.4, 1.2, 1.8]}
  obstacles:
    - name: ball
      shape: sphere
      radius: 0.05
      known: false
      pose: {xyz: [0.45, -0.75, 0.95]}
      motion:
        - {t: 0.0, xyz: [0.45, -0.75, 0.95]}
        - {t: 2.0, xyz: [0.45, -0.25, 0.95]}   # would touch the forearm
        - {t: 3.0, xyz: [0.45, -0.25, 0.95]}
        - {t: 4.5, xyz: [0.45, -0.75, 0.95]}   # and leaves
