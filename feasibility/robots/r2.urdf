<?xml version="1.0"?>
<!--
  R2: two-link planar arm as modelled by Y. Cao, J. Cao, Y. Song,
  "Practical prescribed time control of Euler-Lagrange systems with
  partial/full state constraints: a settling time regulator-based approach",
  IEEE Trans. Cybernetics 52(12), 2022 (numbers read from the simulation
  script the authors published with it, case_one_with_different_control_
  schemes.m; only numerical facts are used).

  m1 = 2 kg, m2 = 0.85 kg, l1 = 0.35 m, l2 = 0.31 m,
  I1 = 0.061125 kg m^2, I2 = 0.02042 kg m^2 (about each COM, rotation axis).
  The closed-form inertia matrix of that model has M11 = m1 l1^2 + I1 + ...,
  so the COM of link 1 sits at distance l1 from joint 1 (the elbow) and the
  COM of link 2 at distance l2 from joint 2 (the tip).  Gravity term
  G1 = (m1 l1 + m2 l1) g cos q1 + m2 l2 g cos(q1 + q2) (textbook form);
  the paper uses g = 9.8 m/s^2 (set by the loader, not by this file).

  Frame convention: links along +x, both joint axes (0, -1, 0), gravity -z,
  so q = 0 is the horizontal stretched arm and positive q lifts the arm.
  Only the inertia about y matters for this planar motion; ixx is a
  negligible placeholder and izz equals iyy (thin body in the x-z plane).
  Joint range +-pi and velocity 10 rad/s are placeholders (no published
  hardware limits); effort 25 N m is the comparison study's input bound.
  Licence of the source: the script carries no licence statement; no file
  of it is reused, only published physical parameters (see SOURCES.md).
-->
<robot name="r2">
  <link name="r2_base"/>
  <link name="r2_link_1">
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="1e-06" iyy="0.061125" izz="0.061125" ixy="0" ixz="0" iyz="0"/>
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
      <origin xyz="0.31 0 0" rpy="0 0 0"/>
      <mass value="0.85"/>
      <inertia ixx="1e-06" iyy="0.02042" izz="0.02042" ixy="0" ixz="0" iyz="0"/>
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
