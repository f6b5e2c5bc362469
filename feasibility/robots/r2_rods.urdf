<?xml version="1.0"?>
<!--
  R2 uniform-rod variant: the two-link planar arm with the masses and
  lengths of Cao, Cao & Song (IEEE T-Cyb 52(12), 2022), m = 2, 0.85 kg,
  l = 0.35, 0.31 m, modelled as uniform rods: COM at mid-link and
  inertia about the rotation axis m l^2 / 12, rounded as in the parameter
  set of the planar R2 description published by S. Kashyap (IISc),
  Apache-2.0: 0.0205 and 0.0068 kg m^2 (exact m l^2/12: 0.020417, 0.0068071).

  Frame convention: links along +x, both joint axes (0, -1, 0), gravity -z;
  q = 0 is the horizontal stretched arm.  Effort 25 N m, range +-pi,
  velocity 10 rad/s as in that parameter set.
-->
<robot name="r2_rods">
  <link name="r2_base"/>
  <link name="r2_link_1">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.000133334" iyy="0.0205" izz="0.0205" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="r2_joint_1" type="revolute">
    <parent link="r2_base"/>
    <child link="r2_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1415926535" upper="3.1415926535" effort="25.0" velocity="10.0"/>
  </joint>
  <link name="r2_link_2">
    <inertial>
      <origin xyz="0.155 0 0" rpy="0 0 0"/>
      <mass value="0.85"/>
      <inertia ixx="5.667e-05" iyy="0.0068" izz="0.0068" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="r2_joint_2" type="revolute">
    <parent link="r2_link_1"/>
    <child link="r2_link_2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1415926535" upper="3.1415926535" effort="25.0" velocity="10.0"/>
  </joint>
  <!-- tip of link 2 -->
  <link name="r2_link_ee"/>
  <joint name="r2_joint_ee" type="fixed">
    <parent link="r2_link_2"/>
    <child link="r2_link_ee"/>
    <origin xyz="0.31 0 0" rpy="0 0 0"/>
  </joint>
</robot>
