<?xml version="1.0"?>
<!-- wbc's own model of the Fetch mobile manipulator.
     Written by the wbc project: kinematic and inertial parameters are the published physical facts
     listed in robots/fetch/README.md; all geometry is primitive (boxes, cylinders), made for wbc.
     No mesh files, nothing from the manufacturer's description package. -->
<robot name="fetch">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.0036 0.0 0.007375" rpy="0 0 0"/>
      <mass value="70.1294"/>
      <inertia ixx="1.225" ixy="0.0099" ixz="0.0062" iyy="1.2853" iyz="-0.0034" izz="0.987"/>
    </inertial>
    <visual name="base_link_body">
      <origin xyz="0 0 0.195975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.28" length="0.34"/></geometry>
      <material name="base_link_body_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="base_link_body">
      <origin xyz="0 0 0.195975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.28" length="0.34"/></geometry>
    </collision>
    <visual name="base_link_top_front">
      <origin xyz="0.2 0 0.375975" rpy="0 0 0"/>
      <geometry><box size="0.1 0.3 0.04"/></geometry>
      <material name="base_link_top_front_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="base_link_top_front">
      <origin xyz="0.2 0 0.375975" rpy="0 0 0"/>
      <geometry><box size="0.1 0.3 0.04"/></geometry>
    </collision>
  </link>
  <link name="r_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.3542"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0045"/>
    </inertial>
    <visual name="r_wheel_link_wheel">
      <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0385"/></geometry>
      <material name="r_wheel_link_wheel_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="r_wheel_link_wheel">
      <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0385"/></geometry>
    </collision>
  </link>
  <link name="l_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.3542"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0045"/>
    </inertial>
    <visual name="l_wheel_link_wheel">
      <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0385"/></geometry>
      <material name="l_wheel_link_wheel_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="l_wheel_link_wheel">
      <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0385"/></geometry>
    </collision>
  </link>
  <link name="torso_fixed_link">
    <inertial>
      <origin xyz="-0.0722 0.0057 0.2656" rpy="0 0 0"/>
      <mass value="13.2775"/>
      <inertia ixx="0.3861" ixy="0.0015" ixz="-0.0102" iyy="0.3388" iyz="0.0117" izz="0.1018"/>
    </inertial>
    <visual name="torso_fixed_link_collar">
      <origin xyz="0 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.23 0.31 0.08"/></geometry>
      <material name="torso_fixed_link_collar_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="torso_fixed_link_collar">
      <origin xyz="0 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.23 0.31 0.08"/></geometry>
    </collision>
  </link>
  <link name="torso_lift_link">
    <inertial>
      <origin xyz="-0.0013 -0.0009 0.2935" rpy="0 0 0"/>
      <mass value="10.7796"/>
      <inertia ixx="0.3354" ixy="0.0" ixz="-0.0162" iyy="0.3354" iyz="-0.0006" izz="0.0954"/>
    </inertial>
    <visual name="torso_lift_link_column">
      <origin xyz="-0.065 0 0.3" rpy="0 0 0"/>
      <geometry><box size="0.21 0.29 0.64"/></geometry>
      <material name="torso_lift_link_column_colour"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision name="torso_lift_link_column">
      <origin xyz="-0.065 0 0.3" rpy="0 0 0"/>
      <geometry><box size="0.21 0.29 0.64"/></geometry>
    </collision>
    <visual name="torso_lift_link_shoulder_mount">
      <origin xyz="0.09 0 0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="torso_lift_link_shoulder_mount_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="torso_lift_link_shoulder_mount">
      <origin xyz="0.09 0 0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="bellows_link">
    <inertial>
      <origin xyz="0.0191320000286228 0 -0.134861625443387" rpy="0 0 0"/>
      <mass value="0.169374038216602"/>
      <inertia ixx="0.00331159128762117" ixy="0" ixz="-5.38622201018293E-08" iyy="0.00174447292786627" iyz="0" izz="0.00169417568121457"/>
    </inertial>
    <visual name="bellows_link_bellows">
      <origin xyz="-0.065 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.2 0.27 0.3"/></geometry>
      <material name="bellows_link_bellows_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="bellows_link_bellows">
      <origin xyz="-0.065 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.2 0.27 0.3"/></geometry>
    </collision>
  </link>
  <link name="bellows_link2">
    <inertial>
      <origin xyz="0.0191320000286228 0 -0.134861625443387" rpy="0 0 0"/>
      <mass value="0.169374038216602"/>
      <inertia ixx="0.00331159128762117" ixy="0" ixz="-5.38622201018293E-08" iyy="0.00174447292786627" iyz="0" izz="0.00169417568121457"/>
    </inertial>
  </link>
  <link name="head_pan_link">
    <inertial>
      <origin xyz="0.0321 0.0161 0.0390" rpy="0 0 0"/>
      <mass value="2.2556"/>
      <inertia ixx="0.0129" ixy="0.0002" ixz="0.0007" iyy="0.0095" iyz="-0.0" izz="0.0184"/>
    </inertial>
    <visual name="head_pan_link_neck">
      <origin xyz="0.04 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.26 0.08"/></geometry>
      <material name="head_pan_link_neck_colour"><color rgba="0.9 0.9 0.9 1"/></material>
    </visual>
    <collision name="head_pan_link_neck">
      <origin xyz="0.04 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.24 0.26 0.08"/></geometry>
    </collision>
  </link>
  <link name="head_tilt_link">
    <inertial>
      <origin xyz="0.0081 0.0025 0.0113" rpy="0 0 0"/>
      <mass value="0.9087"/>
      <inertia ixx="0.0061" ixy="-0.0" ixz="0.0002" iyy="0.0014" iyz="-0.0001" izz="0.0061"/>
    </inertial>
    <visual name="head_tilt_link_head">
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.18 0.30 0.16"/></geometry>
      <material name="head_tilt_link_head_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="head_tilt_link_head">
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.18 0.30 0.16"/></geometry>
    </collision>
  </link>
  <link name="head_camera_link">
    <visual name="head_camera_link_camera">
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.18 0.03"/></geometry>
      <material name="head_camera_link_camera_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="head_camera_link_camera">
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.18 0.03"/></geometry>
    </collision>
  </link>
  <link name="head_camera_rgb_frame">
  </link>
  <link name="head_camera_rgb_optical_frame">
  </link>
  <link name="head_camera_depth_frame">
  </link>
  <link name="head_camera_depth_optical_frame">
  </link>
  <link name="shoulder_pan_link">
    <inertial>
      <origin xyz="0.0927 -0.0056 0.0564" rpy="0 0 0"/>
      <mass value="2.5587"/>
      <inertia ixx="0.0043" ixy="-0.0001" ixz="0.001" iyy="0.0087" iyz="-0.0001" izz="0.0087"/>
    </inertial>
    <visual name="shoulder_pan_link_pan_housing">
      <origin xyz="0.055 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="shoulder_pan_link_pan_housing_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="shoulder_pan_link_pan_housing">
      <origin xyz="0.055 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="shoulder_lift_link">
    <inertial>
      <origin xyz="0.1432 0.0072 -0.0001" rpy="0 0 0"/>
      <mass value="2.6615"/>
      <inertia ixx="0.0028" ixy="-0.0021" ixz="-0.0" iyy="0.0111" iyz="-0.0" izz="0.0112"/>
    </inertial>
    <visual name="shoulder_lift_link_upperarm">
      <origin xyz="0.11 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
      <material name="shoulder_lift_link_upperarm_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="shoulder_lift_link_upperarm">
      <origin xyz="0.11 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="upperarm_roll_link">
    <inertial>
      <origin xyz="0.1165 0.0014 0.0000" rpy="0 0 0"/>
      <mass value="2.3311"/>
      <inertia ixx="0.0019" ixy="-0.0001" ixz="0.0" iyy="0.0045" iyz="0.0" izz="0.0047"/>
    </inertial>
    <visual name="upperarm_roll_link_roll_housing">
      <origin xyz="0.065 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="upperarm_roll_link_roll_housing_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="upperarm_roll_link_roll_housing">
      <origin xyz="0.065 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="elbow_flex_link">
    <inertial>
      <origin xyz="0.1279 0.0073 0.0000" rpy="0 0 0"/>
      <mass value="2.1299"/>
      <inertia ixx="0.0024" ixy="-0.0016" ixz="0.0" iyy="0.0082" iyz="-0.0" izz="0.0084"/>
    </inertial>
    <visual name="elbow_flex_link_forearm">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.18"/></geometry>
      <material name="elbow_flex_link_forearm_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="elbow_flex_link_forearm">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.18"/></geometry>
    </collision>
  </link>
  <link name="forearm_roll_link">
    <inertial>
      <origin xyz="0.1097 -0.0266 0.0000" rpy="0 0 0"/>
      <mass value="1.6563"/>
      <inertia ixx="0.0016" ixy="-0.0003" ixz="0.0" iyy="0.003" iyz="-0.0" izz="0.0035"/>
    </inertial>
    <visual name="forearm_roll_link_roll_housing">
      <origin xyz="0.062 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="forearm_roll_link_roll_housing_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="forearm_roll_link_roll_housing">
      <origin xyz="0.062 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
  </link>
  <link name="wrist_flex_link">
    <inertial>
      <origin xyz="0.0882 0.0009 -0.0001" rpy="0 0 0"/>
      <mass value="1.725"/>
      <inertia ixx="0.0018" ixy="-0.0001" ixz="-0.0" iyy="0.0042" iyz="0.0" izz="0.0042"/>
    </inertial>
    <visual name="wrist_flex_link_wrist">
      <origin xyz="0.07 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.045" length="0.13"/></geometry>
      <material name="wrist_flex_link_wrist_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="wrist_flex_link_wrist">
      <origin xyz="0.07 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.045" length="0.13"/></geometry>
    </collision>
  </link>
  <link name="wrist_roll_link">
    <inertial>
      <origin xyz="0.0095 0.0004 -0.0002" rpy="0 0 0"/>
      <mass value="0.1354"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="wrist_roll_link_flange">
      <origin xyz="0.025 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
      <material name="wrist_roll_link_flange_colour"><color rgba="0.086 0.506 0.767 1"/></material>
    </visual>
    <collision name="wrist_roll_link_flange">
      <origin xyz="0.025 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="gripper_link">
    <inertial>
      <origin xyz="-0.0900 -0.0001 -0.0017" rpy="0 0 0"/>
      <mass value="1.5175"/>
      <inertia ixx="0.0013" ixy="-0.0" ixz="0.0" iyy="0.0019" iyz="-0.0" izz="0.0024"/>
    </inertial>
    <visual name="gripper_link_palm">
      <origin xyz="-0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.12 0.06"/></geometry>
      <material name="gripper_link_palm_colour"><color rgba="0.356 0.361 0.376 1"/></material>
    </visual>
    <collision name="gripper_link_palm">
      <origin xyz="-0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.12 0.06"/></geometry>
    </collision>
  </link>
  <link name="r_gripper_finger_link">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.0798"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="r_gripper_finger_link_finger">
      <origin xyz="0.0 -0.009425 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.012 0.03"/></geometry>
      <material name="r_gripper_finger_link_finger_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="r_gripper_finger_link_finger">
      <origin xyz="0.0 -0.009425 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.012 0.03"/></geometry>
    </collision>
  </link>
  <link name="l_gripper_finger_link">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.0798"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="l_gripper_finger_link_finger">
      <origin xyz="0.0 0.009425 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.012 0.03"/></geometry>
      <material name="l_gripper_finger_link_finger_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="l_gripper_finger_link_finger">
      <origin xyz="0.0 0.009425 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.012 0.03"/></geometry>
    </collision>
  </link>
  <link name="estop_link">
    <inertial>
      <origin xyz="0.002434512737072 -0.00330608315239905 0.00665139196650039" rpy="0 0 0"/>
      <mass value="0.00196130439134723"/>
      <inertia ixx="3.02810026604417E-07" ixy="-1.5862023118056E-08" ixz="3.16561396557437E-08" iyy="2.93322917127605E-07" iyz="-4.28833522751273E-08" izz="2.28513272627183E-07"/>
    </inertial>
    <visual name="estop_link_estop">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.02"/></geometry>
      <material name="estop_link_estop_colour"><color rgba="0.8 0.1 0.1 1"/></material>
    </visual>
  </link>
  <link name="laser_link">
    <inertial>
      <origin xyz="-0.0306228970175641 0.0007091682908278 0.0551974119471302" rpy="0 0 0"/>
      <mass value="0.00833634573995571"/>
      <inertia ixx="1.01866461240801E-06" ixy="-5.88447626567756E-08" ixz="7.83857244757914E-08" iyy="5.10039589974707E-07" iyz="-7.12664289617235E-09" izz="1.28270671527309E-06"/>
    </inertial>
    <visual name="laser_link_laser">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.05"/></geometry>
      <material name="laser_link_laser_colour"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision name="laser_link_laser">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="r_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="r_wheel_link"/>
    <origin xyz="0.0012914 -0.18738 0.0613" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>
  <joint name="l_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="l_wheel_link"/>
    <origin xyz="0.0012914 0.18738 0.0613" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.086875 0 0.383405" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.38615" effort="450.0" velocity="0.1"/>
    <dynamics damping="100.0"/>
  </joint>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0.053125 0 0.603001417713939" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="0.32" velocity="1.57"/>
  </joint>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.14253 0 0.057999" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.76" upper="1.45" effort="0.68" velocity="1.57"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="shoulder_pan_link"/>
    <origin xyz="0.119525 0 0.34858" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6056" upper="1.6056" effort="33.82" velocity="1.256"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_pan_link"/>
    <child link="shoulder_lift_link"/>
    <origin xyz="0.117 0 0.0599999999999999" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.221" upper="1.518" effort="131.76" velocity="1.454"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="upperarm_roll_joint" type="continuous">
    <parent link="shoulder_lift_link"/>
    <child link="upperarm_roll_link"/>
    <origin xyz="0.219 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="76.94" velocity="1.571"/>
    <dynamics damping="5.0"/>
  </joint>
  <joint name="elbow_flex_joint" type="revolute">
    <parent link="upperarm_roll_link"/>
    <child link="elbow_flex_link"/>
    <origin xyz="0.133 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.251" upper="2.251" effort="66.18" velocity="1.521"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="forearm_roll_joint" type="continuous">
    <parent link="elbow_flex_link"/>
    <child link="forearm_roll_link"/>
    <origin xyz="0.197 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="29.35" velocity="1.571"/>
    <dynamics damping="5.0"/>
  </joint>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="forearm_roll_link"/>
    <child link="wrist_flex_link"/>
    <origin xyz="0.1245 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.16" upper="2.16" effort="25.7" velocity="2.268"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="wrist_roll_joint" type="continuous">
    <parent link="wrist_flex_link"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0.1385 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="7.36" velocity="2.268"/>
    <dynamics damping="5.0"/>
  </joint>
  <joint name="gripper_axis" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="gripper_link"/>
    <origin xyz="0.16645 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="r_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="r_gripper_finger_link"/>
    <origin xyz="0 0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.05" effort="60" velocity="0.05"/>
    <dynamics damping="100.0"/>
  </joint>
  <joint name="l_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="l_gripper_finger_link"/>
    <origin xyz="0 -0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.05" effort="60" velocity="0.05"/>
    <dynamics damping="100.0"/>
  </joint>
  <joint name="bellows_joint" type="fixed">
    <parent link="torso_lift_link"/>
    <child link="bellows_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="bellows_joint2" type="fixed">
    <parent link="torso_lift_link"/>
    <child link="bellows_link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="estop_joint" type="fixed">
    <parent link="base_link"/>
    <child link="estop_link"/>
    <origin xyz="-0.12465 0.23892 0.317245" rpy="1.5708 0 0"/>
  </joint>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser_link"/>
    <origin xyz="0.235 0 0.293775" rpy="3.14159265359 0 0"/>
  </joint>
  <joint name="torso_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso_fixed_link"/>
    <origin xyz="-0.086875 0 0.3834" rpy="0 0 0"/>
  </joint>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.055 0 0.0225" rpy="0 0 0"/>
  </joint>
  <joint name="head_camera_rgb_joint" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_rgb_frame"/>
    <origin xyz="0 0.02 0" rpy="0 0 0"/>
  </joint>
  <joint name="head_camera_rgb_optical_joint" type="fixed">
    <parent link="head_camera_rgb_frame"/>
    <child link="head_camera_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.57079632679 0 -1.57079632679"/>
  </joint>
  <joint name="head_camera_depth_joint" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_depth_frame"/>
    <origin xyz="0 0.045 0" rpy="0 0 0"/>
  </joint>
  <joint name="head_camera_depth_optical_joint" type="fixed">
    <parent link="head_camera_depth_frame"/>
    <child link="head_camera_depth_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.57079632679 0 -1.57079632679"/>
  </joint>
</robot>
