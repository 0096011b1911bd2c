<?xml version="1.0"?>
<!--
  A KUKA LWR IV-like 7-dof arm, written by the collab project (not a KUKA file).

  Where the figures come from
  ===========================
  Kinematics: standard Denavit-Hartenberg parameters of the LWR IV, a_i = 0 for every joint,
    d     = (0.3105, 0, 0.4, 0, 0.39, 0, 0.078) m,
    alpha = (pi/2, -pi/2, -pi/2, pi/2, pi/2, -pi/2, 0) rad,
  as used for this arm in the Sapienza line of work (e.g. Flacco, Kroeger, De Luca, Khatib, ICRA
  2012; Magrini, Flacco, De Luca, IROS 2014) and in the identification of Jubien, Gautier and Janot
  (IFAC 2014). In URDF terms, link_i has its frame at DH frame i-1 turned by q_i about z_{i-1}; the
  origin of joint i+1 is the fixed part of the DH step, Tz(d_i) Rx(alpha_i), written as
  xyz = "0 0 d_i", rpy = "alpha_i 0 0". At q = 0 the arm stands straight up.

  Limits: KUKA's LWR 4+ specification.
    position +-170, 120, 170, 120, 170, 120, 170 deg,
    velocity 110, 110, 128, 128, 204, 184, 184 deg/s,
    torque   176, 176, 100, 100, 100, 38, 38 Nm.
  Radians written here to 6 decimals.

  Masses: the arm weighs about 16 kg (LWR 4+ data sheet). KUKA publishes no per-link figures, so
  the 16 kg are shared out by the size of each link's drive (the three big drives of the shoulder
  and upper arm carry most): base 2.0, links 1-7: 2.7, 2.7, 2.5, 2.4, 1.7, 1.6, 0.4 kg (sum 16.0).
  Centres of mass: the middle of each link's collision capsule (lwr4.toml).
  Inertias: a solid cylinder of the capsule's radius r and segment length L about the centre of
  mass, axes along the link frame: m r^2 / 2 about the capsule axis, m (3 r^2 + L^2) / 12 about the
  other two. They are plausible, not identified: the simulator's "true" arm perturbs them.
  Reflected rotor inertias (armature) and the acceleration and jerk limits are in lwr4.toml, since
  URDF has no field for them.
-->
<robot name="lwr4">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.055"/>
      <mass value="2.0"/>
      <inertia ixx="0.00522" iyy="0.00522" izz="0.00640" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="1.919862" effort="176"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.215"/>
      <mass value="2.7"/>
      <inertia ixx="0.01143" iyy="0.01143" izz="0.00662" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.3105" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094395" upper="2.094395" velocity="1.919862" effort="176"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0 0.1 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.01231" iyy="0.00662" izz="0.01231" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="2.234021" effort="100"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.01140" iyy="0.01140" izz="0.00613" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.4" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094395" upper="2.094395" velocity="2.234021" effort="100"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0 -0.0975 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.01055" iyy="0.00588" izz="0.01055" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="3.560472" effort="100"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0.2925"/>
      <mass value="1.7"/>
      <inertia ixx="0.00718" iyy="0.00718" izz="0.00359" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.39" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094395" upper="2.094395" velocity="3.211406" effort="38"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0 0.015 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00208" iyy="0.00392" izz="0.00208" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="joint_7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="3.211406" effort="38"/>
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0 0 0.055"/>
      <mass value="0.4"/>
      <inertia ixx="0.00029" iyy="0.00029" izz="0.00040" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- The flange: DH frame 7, Tz(d_7) Rx(alpha_7 = 0) from link_7. -->
  <joint name="flange_joint" type="fixed">
    <parent link="link_7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>

  <!-- A massless 10 cm tool (a parallel gripper's centre point) on the flange. -->
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
