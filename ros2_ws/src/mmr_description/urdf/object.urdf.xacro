<?xml version="1.0"?>
<!-- Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0. -->
<!--
  The handled rigid object {O} (Assumption 4.2): one box whose link frame is its centre of
  gravity, principal axes along the box edges. Mass, inertia and size from config/<set>.yaml.
  Argument: params_file (absolute path of the YAML).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="object">
  <xacro:arg name="params_file" default=""/>
  <xacro:property name="O" value="${xacro.load_yaml('$(arg params_file)')['object']}"/>
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="${O['mass']}"/>
      <inertia ixx="${O['inertia'][0]}" ixy="0" ixz="0" iyy="${O['inertia'][1]}" iyz="0"
               izz="${O['inertia'][2]}"/>
    </inertial>
    <visual>
      <geometry><box size="${O['size'][0]} ${O['size'][1]} ${O['size'][2]}"/></geometry>
    </visual>
    <collision>
      <geometry><box size="${O['size'][0]} ${O['size'][1]} ${O['size'][2]}"/></geometry>
    </collision>
  </link>
</robot>
