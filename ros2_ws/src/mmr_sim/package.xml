<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmr_sim</name>
  <version>0.1.0</version>
  <description>PyBullet simulation of N mobile manipulators carrying one object; the sim node.</description>
  <maintainer email="eng@mmr.local">mmr engineers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mmr_control</exec_depend>
  <exec_depend>mmr_description</exec_depend>
  <exec_depend>mmr_hw</exec_depend>
  <exec_depend>mmr_msgs</exec_depend>
  <exec_depend>mmr_ros</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
