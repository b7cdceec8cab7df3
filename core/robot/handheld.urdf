<?xml version="1.0"?>
<!--
  gazeintent's handheld robot: a STAND-IN geometry, to be replaced by the real robot's URDF.

  The published papers on the cooperative handheld robot give no link lengths, so this file chooses a
  plausible one: a handle (the base link, held by the user and tracked by motion capture) carrying a
  6-DoF serial tip mechanism built from Dynamixel XM430-class servos (about 82 g and 28.5 x 46.5 x 34 mm
  each; 4.1 N·m stall torque, about 4.8 rad/s no-load at 12 V). The tip is 0.28 m in front of the
  handle frame's origin at zero joint angles.

  Handle frame (gazeintent.frames.nominal_handle_pose): +x forward (the tip's direction at zero joint
  angles), +z up, +y to the user's left. The tip frame "tip" points along its own +x axis; the
  kinematics points that axis through the target on the task surface.

  Every joint is `revolute` with limits (a `continuous` joint would give Pinocchio two configuration
  values per joint). The retreat ("crouch") pose and the tip frame's name live beside this file in
  handheld.json (see gazeintent.robot.description). To use your own robot, point the kinematics
  plugin's `urdf_path` at your file and put a `<stem>.json` beside it, or give `tip_frame` and
  `crouch_rad` in the plugin's params (docs/actuator.md).
-->
<robot name="gazeintent_handheld">
  <link name="handle">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0004"/>
    </inertial>
  </link>

  <!-- 1: yaw of the whole mechanism about the handle's up axis -->
  <joint name="base_yaw" type="revolute">
    <parent link="handle"/>
    <child link="base_link"/>
    <origin xyz="0.06 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.015"/><mass value="0.082"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="1e-5"/></inertial>
  </link>

  <!-- 2: shoulder pitch (positive tips the arm down, right-handed about +y) -->
  <joint name="shoulder_pitch" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.045 0 0"/><mass value="0.10"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="8e-5" iyz="0" izz="8e-5"/></inertial>
  </link>

  <!-- 3: elbow pitch -->
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.09 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.015 0 0"/><mass value="0.09"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="3e-5"/></inertial>
  </link>

  <!-- 4: forearm roll about the arm's own axis -->
  <joint name="forearm_roll" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.6" upper="2.6" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="wrist">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.09"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="3e-5"/></inertial>
  </link>

  <!-- 5: wrist pitch -->
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist"/>
    <child link="hand"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.015 0 0"/><mass value="0.085"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial>
  </link>

  <!-- 6: tip roll about the pointing axis (orients the gripper; pointing does not need it) -->
  <joint name="tip_roll" type="revolute">
    <parent link="hand"/>
    <child link="tip_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.6" upper="2.6" effort="4.1" velocity="4.8"/>
  </joint>
  <link name="tip_link">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.03"/>
      <inertia ixx="5e-6" ixy="0" ixz="0" iyy="5e-6" iyz="0" izz="5e-6"/></inertial>
  </link>

  <!-- the pointing tip: its +x axis is the tip axis -->
  <joint name="tip_fixed" type="fixed">
    <parent link="tip_link"/>
    <child link="tip"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
