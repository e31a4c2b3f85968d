<?xml version="1.0"?>
<!--
  planar4r: the lecture's running example, a planar 4R arm moving in a VERTICAL plane.

  Written by hand for nullspace. This is a made-up teaching robot; every number below is
  chosen (an estimate), none is taken from a datasheet or paper.

  Kinematics
    - Four revolute joints with parallel axes. Every joint axis is world -y ("0 -1 0"),
      so the arm moves in the world x-z plane and gravity (-z) loads every joint.
      With axis -y, positive q_i turns the link from +x towards +z, i.e. at the tip
        x = sum_i l_i cos(q_1 + ... + q_i),   z = sum_i l_i sin(q_1 + ... + q_i)
      (the textbook planar formulas, with z playing the role of the usual y).
    - At q = 0 all links lie along world +x. Link lengths l_1..l_4 = 0.5 m each
      (total reach 2.0 m). Joint 1 sits at the origin of planar4r_base.
    - planar4r_tip is fixed at the far end of link 4 (x = 0.5 m in the link 4 frame).

  Inertia (estimates)
    - Link masses m_1..m_4 = 2.0, 1.5, 1.5, 1.0 kg, centre of mass at mid-link (x = 0.25 m).
    - Each link is a slender solid cylinder of length l = 0.5 m and radius r = 0.04 m along x:
        Ixx (about the link axis) = m r^2 / 2
        Iyy = Izz                = m (3 r^2 + l^2) / 12   (-> m l^2 / 12 for r -> 0)
      The small r term keeps the tensor positive definite.
    - planar4r_tip carries a nominal 0.01 kg point-like mass (solid sphere r = 0.01 m,
      I = 2/5 m r^2) only so that no moving link has zero mass; it is negligible.
    - planar4r_base is fixed: 5 kg solid cube of side 0.12 m, I = m a^2 / 6.

  Limits (estimates): position +-2.8 rad, velocity 2 rad/s; effort 150, 100, 50, 50 N m
    (joints 1..4). Outstretched horizontally the arm's weight loads the joints with 51.5, 27.0,
    11.0 and 2.5 N m, so every drive holds the arm with at least 2.9x margin and has torque left
    to brake and to avoid. (Until this version every joint had 50 N m: joint 1 could not hold the
    arm outstretched, and at the torque level gravity alone used up its drive.)

  Collision (estimates): each link is one <cylinder> of radius 0.04 m along its x axis.
    The loader turns a cylinder into a capsule of the same radius whose segment length equals
    the cylinder length, so the cylinder length is l - 2 r = 0.42 m, centred at mid-link:
    the capsule then spans exactly joint to joint (0 .. 0.5 m) and only touches its neighbours.
    The tip carries a small sphere (r = 0.02 m).
-->
<robot name="planar4r">

  <link name="planar4r_base">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry>
        <box size="0.12 0.12 0.12"/>
      </geometry>
    </collision>
  </link>

  <joint name="planar4r_joint_1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="planar4r_base"/>
    <child link="planar4r_link_1"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="150" velocity="2.0"/>
  </joint>

  <link name="planar4r_link_1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0016" ixy="0" ixz="0" iyy="0.0424667" iyz="0" izz="0.0424667"/>
    </inertial>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.42"/>
      </geometry>
    </collision>
  </link>

  <joint name="planar4r_joint_2" type="revolute">
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="planar4r_link_1"/>
    <child link="planar4r_link_2"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="100" velocity="2.0"/>
  </joint>

  <link name="planar4r_link_2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.03185" iyz="0" izz="0.03185"/>
    </inertial>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.42"/>
      </geometry>
    </collision>
  </link>

  <joint name="planar4r_joint_3" type="revolute">
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="planar4r_link_2"/>
    <child link="planar4r_link_3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="50" velocity="2.0"/>
  </joint>

  <link name="planar4r_link_3">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.03185" iyz="0" izz="0.03185"/>
    </inertial>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.42"/>
      </geometry>
    </collision>
  </link>

  <joint name="planar4r_joint_4" type="revolute">
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="planar4r_link_3"/>
    <child link="planar4r_link_4"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="50" velocity="2.0"/>
  </joint>

  <link name="planar4r_link_4">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0212333" iyz="0" izz="0.0212333"/>
    </inertial>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.42"/>
      </geometry>
    </collision>
  </link>

  <joint name="planar4r_tip_joint" type="fixed">
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="planar4r_link_4"/>
    <child link="planar4r_tip"/>
  </joint>

  <link name="planar4r_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
  </link>

</robot>
