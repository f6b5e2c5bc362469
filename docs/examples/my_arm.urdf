<?xml version="1.0"?>
<!-- A three-joint arm used by the worked example of the user guide: a yaw
     joint at the base, then a shoulder and an elbow that pitch about y.
     Links are uniform aluminium-like tubes; numbers are illustrative. -->
<robot name="my_arm">
  <link name="base"/>

  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="1.5" effort="40"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0080" ixy="0" ixz="0" iyy="0.0080" iyz="0" izz="0.0020"/>
    </inertial>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="column"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" velocity="1.5" effort="60"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.20" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0205" ixy="0" ixz="0" iyy="0.0205" iyz="0" izz="0.0010"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" velocity="2.0" effort="25"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0062" ixy="0" ixz="0" iyy="0.0062" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
</robot>
