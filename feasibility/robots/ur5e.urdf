<?xml version="1.0"?>
<!--
  Universal Robots UR5e, 6 revolute joints, fixed base.
  Kinematics (d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333,
  d5 = 0.0997, d6 = 0.0996 m) and inertial parameters (masses 3.761, 8.058,
  2.846, 1.37, 1.3, 0.365 kg with the cylinder-approximated inertias; base
  4.0 kg) from the UR5e configuration of Universal Robots' ROS 2
  description (config/ur5e/*.yaml), limits: +-2 pi (elbow +-pi), pi rad/s,
  150, 150, 150, 28, 28, 28 N m, zero damping and friction.
  Source licence: BSD-3-Clause, (c) Universal Robots A/S.
  Layout and names written for this project: the base's half-turn about z
  is folded into joint 1's origin; the upper-arm and forearm inertias are
  expressed directly in link axes (ixx <-> izz of the 90 deg-pitched COM
  frame).  The tiny z offsets of joints 5 and 6 (~2e-11 m) are the residue
  of the description's rounded 90 deg twist and are kept for exact parity.
-->
<robot name="ur5e">
  <!-- base, bolted to the world -->
  <link name="ur5e_link_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443333156" iyy="0.00443333156" izz="0.0072" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="ur5e_link_1">
    <inertial>
      <origin xyz="0.0 -0.00193 -0.02561" rpy="0 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.010267499999999999" iyy="0.010267499999999999" izz="0.00666" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_1" type="revolute">
    <parent link="ur5e_link_0"/>
    <child link="ur5e_link_1"/>
    <origin xyz="0 0 0.1625" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="ur5e_link_2">
    <inertial>
      <origin xyz="-0.2125 0.0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0151074" iyy="0.13388583541666665" izz="0.13388583541666665" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_2" type="revolute">
    <parent link="ur5e_link_1"/>
    <child link="ur5e_link_2"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="ur5e_link_3">
    <inertial>
      <origin xyz="-0.2422 0.0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.004095" iyy="0.03120936758333333" izz="0.03120936758333333" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_3" type="revolute">
    <parent link="ur5e_link_2"/>
    <child link="ur5e_link_3"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="ur5e_link_4">
    <inertial>
      <origin xyz="0.0 -0.01634 -0.0018" rpy="0 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.0025599" iyy="0.0025599" izz="0.0021942" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_4" type="revolute">
    <parent link="ur5e_link_3"/>
    <child link="ur5e_link_4"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="ur5e_link_5">
    <inertial>
      <origin xyz="0.0 0.01634 -0.0018" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0025599" iyy="0.0025599" izz="0.0021942" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_5" type="revolute">
    <parent link="ur5e_link_4"/>
    <child link="ur5e_link_5"/>
    <origin xyz="0 -0.0997 -2.044881182297852e-11" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="ur5e_link_6">
    <inertial>
      <origin xyz="0.0 0.0 -0.001159" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="9.890414008333333e-05" iyy="9.890414008333333e-05" izz="0.0001321171875" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="ur5e_joint_6" type="revolute">
    <parent link="ur5e_link_5"/>
    <child link="ur5e_link_6"/>
    <origin xyz="0 0.0996 -2.042830148012698e-11" rpy="1.570796326589793 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- tool flange (z out of the flange) -->
  <link name="ur5e_link_ee"/>
  <joint name="ur5e_joint_ee" type="fixed">
    <parent link="ur5e_link_6"/>
    <child link="ur5e_link_ee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
