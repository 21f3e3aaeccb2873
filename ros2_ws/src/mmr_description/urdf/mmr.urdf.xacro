<?xml version="1.0"?>
<!-- Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0. -->
<!--
  Mobile manipulator robot (MMR) of the thesis: a differential-drive platform (two driven front
  wheels, two passive rear ball casters) carrying a 4-joint arm (waist yaw, shoulder pitch, elbow
  pitch, wrist roll) with a fixed grasp frame {T_ic} at the end-effector.

  Frame convention (VDC, (4.14)): every actuated joint turns about the z-axis of its child link
  frame, so that tau = z^T F with z = [0 0 0 0 0 1]^T holds literally for every link frame B_j.
  Geometry and inertia come from a parameter YAML (config/<set>.yaml) passed as params_file.
  See docs/models.md for every frame, axis and number.

  Arguments: params_file (absolute path of the YAML), prefix (prepended to every link and joint
  name, default empty).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="mmr">
  <xacro:arg name="params_file" default=""/>
  <xacro:arg name="prefix" default=""/>
  <xacro:property name="P" value="${xacro.load_yaml('$(arg params_file)')}"/>
  <xacro:property name="prefix" value="$(arg prefix)"/>
  <xacro:property name="pf" value="${P['platform']}"/>
  <xacro:property name="wh" value="${P['wheel']}"/>
  <xacro:property name="arm" value="${P['arm']}"/>
  <xacro:property name="L" value="${arm['lengths']}"/>
  <xacro:property name="sec" value="${arm['section']}"/>

  <xacro:macro name="inertial" params="mass com inertia">
    <inertial>
      <origin xyz="${com[0]} ${com[1]} ${com[2]}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${inertia[0]}" ixy="0" ixz="0" iyy="${inertia[1]}" iyz="0" izz="${inertia[2]}"/>
    </inertial>
  </xacro:macro>

  <!-- Platform {v}: origin at the driven-wheel axle midpoint on the ground, x forward, z up. -->
  <link name="${prefix}base_link">
    <xacro:inertial mass="${pf['mass']}" com="${pf['com']}" inertia="${pf['inertia']}"/>
    <visual>
      <origin xyz="${pf['box_center'][0]} ${pf['box_center'][1]} ${pf['box_center'][2]}"/>
      <geometry><box size="${pf['box_size'][0]} ${pf['box_size'][1]} ${pf['box_size'][2]}"/></geometry>
    </visual>
    <collision>
      <origin xyz="${pf['box_center'][0]} ${pf['box_center'][1]} ${pf['box_center'][2]}"/>
      <geometry><box size="${pf['box_size'][0]} ${pf['box_size'][1]} ${pf['box_size'][2]}"/></geometry>
    </collision>
    <!-- Passive rear wheels: frictionless ball casters touching the ground at z = 0. -->
    <xacro:macro name="caster" params="xy">
      <visual>
        <origin xyz="${xy[0]} ${xy[1]} ${P['caster']['radius']}"/>
        <geometry><sphere radius="${P['caster']['radius']}"/></geometry>
      </visual>
      <collision>
        <origin xyz="${xy[0]} ${xy[1]} ${P['caster']['radius']}"/>
        <geometry><sphere radius="${P['caster']['radius']}"/></geometry>
      </collision>
    </xacro:macro>
    <xacro:caster xy="${P['caster']['positions'][0]}"/>
    <xacro:caster xy="${P['caster']['positions'][1]}"/>
    <!-- PyBullet reads this: the platform's only ground contacts are the casters, which slide. -->
    <contact>
      <lateral_friction value="0.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
  </link>

  <!-- Driven wheels {B_wR}, {B_wL}: frame z along the axle, pointing to the robot's left, so a
       positive wheel rate drives the robot forward ((3.2)). -->
  <xacro:macro name="wheel" params="side y">
    <link name="${prefix}wheel_${side}">
      <xacro:inertial mass="${wh['mass']}" com="${[0, 0, 0]}" inertia="${wh['inertia']}"/>
      <visual>
        <geometry><cylinder radius="${wh['radius']}" length="${wh['width']}"/></geometry>
      </visual>
      <collision>
        <geometry><cylinder radius="${wh['radius']}" length="${wh['width']}"/></geometry>
      </collision>
      <contact>
        <lateral_friction value="1.0"/>
        <rolling_friction value="0.0"/>
        <spinning_friction value="0.0"/>
      </contact>
    </link>
    <joint name="${prefix}wheel_${side}_joint" type="continuous">
      <parent link="${prefix}base_link"/>
      <child link="${prefix}wheel_${side}"/>
      <origin xyz="0 ${y} ${wh['radius']}" rpy="${-pi/2} 0 0"/>
      <axis xyz="0 0 1"/>
      <limit effort="${wh['effort']}" velocity="${wh['velocity']}"/>
    </joint>
  </xacro:macro>
  <xacro:wheel side="right" y="${-wh['half_track']}"/>
  <xacro:wheel side="left" y="${wh['half_track']}"/>

  <!-- Arm links {B_1}..{B_4}: visual only (no collision shapes, see docs/models.md). -->
  <xacro:macro name="arm_link" params="j com box">
    <link name="${prefix}link_${j}">
      <xacro:inertial mass="${arm['masses'][j-1]}" com="${com}" inertia="${arm['inertias'][j-1]}"/>
      <visual>
        <origin xyz="${com[0]} ${com[1]} ${com[2]}"/>
        <geometry><box size="${box[0]} ${box[1]} ${box[2]}"/></geometry>
      </visual>
    </link>
  </xacro:macro>
  <xacro:macro name="arm_joint" params="j parent xyz rpy">
    <joint name="${prefix}joint_${j}" type="revolute">
      <parent link="${prefix}${parent}"/>
      <child link="${prefix}link_${j}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <axis xyz="0 0 1"/>
      <limit lower="${arm['lower'][j-1]}" upper="${arm['upper'][j-1]}"
             effort="${arm['effort'][j-1]}" velocity="${arm['velocity'][j-1]}"/>
    </joint>
  </xacro:macro>

  <!-- joint_1, waist yaw: z up, on the deck above the CoM, offset d behind the wheel axle. -->
  <xacro:arm_joint j="1" parent="base_link"
                   xyz="${pf['arm_mount'][0]} ${pf['arm_mount'][1]} ${pf['arm_mount'][2]}" rpy="0 0 0"/>
  <xacro:arm_link j="1" com="${[0, 0, L[0]/2]}" box="${[sec[0], sec[1], L[0]]}"/>
  <!-- joint_2, shoulder pitch: link_2 x along the upper arm, y up at q = 0, z = -y of link_1, so
       a positive angle raises the arm. -->
  <xacro:arm_joint j="2" parent="link_1" xyz="0 0 ${L[0]}" rpy="${pi/2} 0 0"/>
  <xacro:arm_link j="2" com="${[L[1]/2, 0, 0]}" box="${[L[1], sec[1], sec[0]]}"/>
  <!-- joint_3, elbow pitch: parallel to joint_2. -->
  <xacro:arm_joint j="3" parent="link_2" xyz="${L[1]} 0 0" rpy="0 0 0"/>
  <xacro:arm_link j="3" com="${[L[2]/2, 0, 0]}" box="${[L[2], sec[1], sec[0]]}"/>
  <!-- joint_4, wrist roll: link_4 z along the forearm (x of link_3), y = y of link_3. -->
  <xacro:arm_joint j="4" parent="link_3" xyz="${L[2]} 0 0" rpy="0 ${pi/2} 0"/>
  <xacro:arm_link j="4" com="${[0, 0, L[3]/2]}" box="${[sec[0], sec[1], L[3]]}"/>

  <!-- Grasp frame {T_ic}: at the hand's tip; x along the approach (forearm) direction, z = y of
       link_4 (up when the arm is in its home plane), y = z x x. -->
  <!-- Massless: an explicit zero inertial keeps PyBullet from defaulting the link to 1 kg, and adds
       nothing when pinocchio merges this fixed link into link_4. -->
  <link name="${prefix}grasp">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="${prefix}grasp_joint" type="fixed">
    <parent link="${prefix}link_4"/>
    <child link="${prefix}grasp"/>
    <origin xyz="0 0 ${L[3]}" rpy="${-pi/2} ${-pi/2} 0"/>
  </joint>
</robot>
