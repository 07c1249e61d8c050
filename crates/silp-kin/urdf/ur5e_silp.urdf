<?xml version="1.0"?>
<!--
  UR5e with a Robotiq 2F-140-sized gripper, for SILP.

  Kinematics: Universal Robots' published standard DH parameters for the UR5e
  ("DH Parameters for calculations of kinematics and dynamics", universal-robots.com):
    d = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996], a = [0, -0.425, -0.3922, 0, 0, 0],
    alpha = [pi/2, 0, 0, pi/2, -pi/2, 0].
  Link frame i is DH frame i-1 turned by theta_i about its z axis, so every joint
  rotates about z and joint i+1's origin is Tz(d_i) Tx(a_i) Rx(alpha_i).
  `base_link` here is UR's DH base frame (the ROS `base` frame), `flange` is `tool0`.

  Collision shapes are primitives: capsules sized from UR's measured link radii
  (physical_parameters.yaml of Universal_Robots_ROS2_Description: shoulder 0.060,
  upper arm 0.054, elbow 0.060, forearm 0.040, wrist 0.045 m; lateral offsets 0.138 and
  0.007 m), rounded up by about 5 mm, and a box for the gripper. `tcp` is the centre of
  the fingertips, 0.235 m below the flange (public 2F-140 models: 0.23-0.24 m closed).

  Active joint limits are SILP's: shoulder pan [-pi/2, 3pi/2], a full turn whose seam lies
  where no configuration with the TCP in the workspace (x >= 0) needs it, so those
  configurations form one connected set (docs/DESIGN.md, "Active joint limits"); shoulder lift [-pi, 0] keeps the upper arm at or above shoulder height; elbow
  [-pi, pi]. The wrist joints keep the UR5e's +-2 pi.
-->
<robot name="ur5e_silp">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><capsule radius="0.076" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.1225"/></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="0 0 0.069" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.138"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.06" length="0.425"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.0725" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.131"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.1961 0 0.007" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.045" length="0.3922"/></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 0.06665" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.1333"/></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.04985" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.0997"/></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.0498" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.0996"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <link name="gripper">
    <collision>
      <origin xyz="0 0 0.1175" rpy="0 0 0"/>
      <geometry><box size="0.15 0.07 0.235"/></geometry>
    </collision>
  </link>
  <link name="tcp"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="4.71238898038469" effort="150" velocity="3.14159"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="0" effort="150" velocity="3.14159"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.14159"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14159"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14159"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14159"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <joint name="gripper_joint" type="fixed">
    <parent link="flange"/><child link="gripper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="gripper"/><child link="tcp"/>
    <origin xyz="0 0 0.235" rpy="0 0 0"/>
  </joint>
</robot>
