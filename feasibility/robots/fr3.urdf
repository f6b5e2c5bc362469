<?xml version="1.0"?>
<!--
  Franka Research 3 arm (no hand), 7 revolute joints, fixed base.
  Kinematics (d1 = 0.333, d3 = 0.316, a4 = 0.0825, d5 = 0.384, a7 = 0.088,
  flange 0.107 m) and inertial parameters (masses 2.3966 (base),
  2.9274653454, 2.9355370338, 2.2449013699, 2.6155955791, 2.3271207594,
  1.8170376524, 0.6271432862 kg, full inertia tensors about the COM) from
  Franka Robotics' FR3 description (robots/fr3/*.yaml); joint ranges,
  torques 87 x 4, 12 x 3 N m, speeds 2.62 x 4, 5.26, 4.18, 5.26 rad/s,
  damping 0.003 and friction 0.2 per joint.  The description's extra
  Franka-specific dynamics attributes (D, K, mu_coulomb, mu_viscous) are
  not URDF and are left out.
  Source licence: Apache-2.0, (c) 2023 Franka Robotics GmbH.
  Layout and names written for this project.
-->
<robot name="fr3">
  <!-- base, bolted to the world -->
  <link name="fr3_link_0">
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.009" iyy="0.0115" izz="0.0085" ixy="0.0" ixz="0.002" iyz="0.0"/>
    </inertial>
  </link>
  <link name="fr3_link_1">
    <inertial>
      <origin xyz="0.0000004128 -0.0181251324 -0.0386035970" rpy="0 0 0"/>
      <mass value="2.9274653454"/>
      <inertia ixx="0.023927316485107913" iyy="0.0224821613275756" izz="0.006350098258530016" ixy="1.3317903455714081e-05" ixz="-0.00011404774918616684" iyz="-0.0019950320628240115"/>
    </inertial>
  </link>
  <joint name="fr3_joint_1" type="revolute">
    <parent link="fr3_link_0"/>
    <child link="fr3_link_1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7437" upper="2.7437" effort="87.0" velocity="2.62"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_2">
    <inertial>
      <origin xyz="0.0031828864 -0.0743221644 0.0088146084" rpy="0 0 0"/>
      <mass value="2.9355370338"/>
      <inertia ixx="0.041938946257609425" iyy="0.02514514885014724" izz="0.06170214472888839" ixy="0.00020257331521090626" ixz="0.004077784227179924" iyz="-0.0042252158006570156"/>
    </inertial>
  </link>
  <joint name="fr3_joint_2" type="revolute">
    <parent link="fr3_link_1"/>
    <child link="fr3_link_2"/>
    <origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7837" upper="1.7837" effort="87.0" velocity="2.62"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_3">
    <inertial>
      <origin xyz="0.0407015686 -0.0048200565 -0.0289730823" rpy="0 0 0"/>
      <mass value="2.2449013699"/>
      <inertia ixx="0.02410142547240885" iyy="0.01974053266708178" izz="0.019044494482244823" ixy="0.002404694559042109" ixz="-0.002856269270114313" iyz="-0.002104212683891874"/>
    </inertial>
  </link>
  <joint name="fr3_joint_3" type="revolute">
    <parent link="fr3_link_2"/>
    <child link="fr3_link_3"/>
    <origin xyz="0 -0.316 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9007" upper="2.9007" effort="87.0" velocity="2.62"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_4">
    <inertial>
      <origin xyz="-0.0459100965 0.0630492960 -0.0085187868" rpy="0 0 0"/>
      <mass value="2.6155955791"/>
      <inertia ixx="0.03452998321913202" iyy="0.028881621933049058" izz="0.04125471171146641" ixy="0.01322552265982813" ixz="0.01015142998484113" iyz="-0.0009762833870704552"/>
    </inertial>
  </link>
  <joint name="fr3_joint_4" type="revolute">
    <parent link="fr3_link_3"/>
    <child link="fr3_link_4"/>
    <origin xyz="0.0825 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0421" upper="-0.1518" effort="87.0" velocity="2.62"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_5">
    <inertial>
      <origin xyz="-0.0016039605 0.0292536262 -0.0972965990" rpy="0 0 0"/>
      <mass value="2.3271207594"/>
      <inertia ixx="0.051610278463662895" iyy="0.04787729713371481" izz="0.016423625579357254" ixy="-0.005715173387783472" ixz="-0.0035673167625872135" iyz="0.010673985108535986"/>
    </inertial>
  </link>
  <joint name="fr3_joint_5" type="revolute">
    <parent link="fr3_link_4"/>
    <child link="fr3_link_5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8065" upper="2.8065" effort="12.0" velocity="5.26"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_6">
    <inertial>
      <origin xyz="0.0597131221 -0.0410294666 -0.0101692726" rpy="0 0 0"/>
      <mass value="1.8170376524"/>
      <inertia ixx="0.005412333594383447" iyy="0.014058329545509979" izz="0.016080817924212554" ixy="0.006193456360285834" ixz="0.0014219289306117652" iyz="-0.0013140753741120031"/>
    </inertial>
  </link>
  <joint name="fr3_joint_6" type="revolute">
    <parent link="fr3_link_5"/>
    <child link="fr3_link_6"/>
    <origin xyz="0 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.5445" upper="4.5169" effort="12.0" velocity="4.18"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <link name="fr3_link_7">
    <inertial>
      <origin xyz="0.0045225817 0.0086261921 -0.0161633251" rpy="0 0 0"/>
      <mass value="0.6271432862"/>
      <inertia ixx="0.00021092389150104718" iyy="0.00017718568002411474" izz="5.993190599659971e-05" ixy="-2.433299114461931e-05" ixz="4.564480393778983e-05" iyz="8.744070223226438e-05"/>
    </inertial>
  </link>
  <joint name="fr3_joint_7" type="revolute">
    <parent link="fr3_link_6"/>
    <child link="fr3_link_7"/>
    <origin xyz="0.088 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0159" upper="3.0159" effort="12.0" velocity="5.26"/>
    <dynamics damping="0.003" friction="0.2"/>
  </joint>
  <!-- flange, 0.107 m beyond joint 7 along its axis -->
  <link name="fr3_link_ee"/>
  <joint name="fr3_joint_ee" type="fixed">
    <parent link="fr3_link_7"/>
    <child link="fr3_link_ee"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
