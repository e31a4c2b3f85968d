# The lecture's functional redundancy: the KUKA LWR carries a ring along a circular hoop. The
# hoop (radius 0.31 m, horizontal, 24 capsule segments) stands in front of the robot; the ring's
# centre, the operational point 12 cm below the flange, slides 0.54 m along its near side, and
# the hoop's tangent turns by 99° on the way. The reference follows the arc (control.path.arc)
# and the task frame travels with it (control.task_frame: path: x radial, y along the tangent,
# z up). The goal controls x, y, z, rx and rz of that frame; the rotation about the tangent (ry),
# free for a ring on a hoop, is left out: 5 of 6 components on a 7-DOF arm. The joint-limit
# objective in the null space uses the free rotation. With `task_frame: world` the same five
# components are taken in the world's axes, which stop matching the hoop as its tangent turns.
# Expected outcome and measured numbers: docs/examples.md.
name: lecture-lwr-hoop
robot:
  urdf: ../../models/urdf/lwr4.urdf
  tool: {xyz: [0, 0, 0.12]}          # the ring's centre
  start: [-0.4, -0.6, 0, 1.2, 0, -1.3416, 0]   # ring at (0.558, -0.236, 0.354), on the hoop
goal:
  pose: {xyz: [0.5578, 0.2359, 0.3535], rpy: [3.14159265, 0, 1.00742]}   # turned with the tangent
  axes: [x, y, z, rx, rz]            # in the task frame: ry, the rotation about the hoop, is free
  tolerance: {position: 0.005, orientation: 0.02}
control:
  strategy: local
  path:
    arc: {center: [0.758, 0, 0.3535], axis: [0, 0, 1]}   # the hoop's centre and axis
  task_frame: path
  max_speed: 0.2
  joint_limit_weight: 20          # a strong pull toward mid-range: it turns the ring about the hoop
  influence_distance: 0.08           # the flange rides 10 cm above the hoop by construction
  unity_gain_distance: 0.04
world:
  bounds: {min: [-1.0, -1.0, -0.05], max: [1.2, 1.0, 1.4]}
  obstacles:
    - {name: table, shape: box, size: [1.6, 1.6, 0.04], pose: {xyz: [0, 0, -0.045]}}
    - {name: hoop_00, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0621, 0.0400, 0.3535], rpy: [1.5707963, 0, 0.130900]}}
    - {name: hoop_01, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0414, 0.1174, 0.3535], rpy: [1.5707963, 0, 0.392699]}}
    - {name: hoop_02, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0014, 0.1867, 0.3535], rpy: [1.5707963, 0, 0.654498]}}
    - {name: hoop_03, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.9447, 0.2434, 0.3535], rpy: [1.5707963, 0, 0.916298]}}
    - {name: hoop_04, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.8754, 0.2834, 0.3535], rpy: [1.5707963, 0, 1.178097]}}
    - {name: hoop_05, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.7980, 0.3041, 0.3535], rpy: [1.5707963, 0, 1.439897]}}
    - {name: hoop_06, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.7180, 0.3041, 0.3535], rpy: [1.5707963, 0, 1.701696]}}
    - {name: hoop_07, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.6406, 0.2834, 0.3535], rpy: [1.5707963, 0, 1.963495]}}
    - {name: hoop_08, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.5713, 0.2434, 0.3535], rpy: [1.5707963, 0, 2.225295]}}
    - {name: hoop_09, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.5146, 0.1867, 0.3535], rpy: [1.5707963, 0, 2.487094]}}
    - {name: hoop_10, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.4746, 0.1174, 0.3535], rpy: [1.5707963, 0, 2.748894]}}
    - {name: hoop_11, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.4539, 0.0400, 0.3535], rpy: [1.5707963, 0, 3.010693]}}
    - {name: hoop_12, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.4539, -0.0400, 0.3535], rpy: [1.5707963, 0, 3.272492]}}
    - {name: hoop_13, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.4746, -0.1174, 0.3535], rpy: [1.5707963, 0, 3.534292]}}
    - {name: hoop_14, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.5146, -0.1867, 0.3535], rpy: [1.5707963, 0, 3.796091]}}
    - {name: hoop_15, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.5713, -0.2434, 0.3535], rpy: [1.5707963, 0, 4.057891]}}
    - {name: hoop_16, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.6406, -0.2834, 0.3535], rpy: [1.5707963, 0, 4.319690]}}
    - {name: hoop_17, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.7180, -0.3041, 0.3535], rpy: [1.5707963, 0, 4.581489]}}
    - {name: hoop_18, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.7980, -0.3041, 0.3535], rpy: [1.5707963, 0, 4.843289]}}
    - {name: hoop_19, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.8754, -0.2834, 0.3535], rpy: [1.5707963, 0, 5.105088]}}
    - {name: hoop_20, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [0.9447, -0.2434, 0.3535], rpy: [1.5707963, 0, 5.366887]}}
    - {name: hoop_21, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0014, -0.1867, 0.3535], rpy: [1.5707963, 0, 5.628687]}}
    - {name: hoop_22, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0414, -0.1174, 0.3535], rpy: [1.5707963, 0, 5.890486]}}
    - {name: hoop_23, shape: capsule, radius: 0.01, length: 0.0808, pose: {xyz: [1.0621, -0.0400, 0.3535], rpy: [1.5707963, 0, 6.152286]}}
