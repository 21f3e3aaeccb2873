<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmr_bringup</name>
  <version>0.1.0</version>
  <description>Scenario files, launch files and the mmr command (run, list, record, report).</description>
  <maintainer email="eng@mmr.local">mmr engineers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mmr_ros</exec_depend>
  <exec_depend>mmr_control</exec_depend>
  <exec_depend>mmr_sim</exec_depend>
  <exec_depend>mmr_hw</exec_depend>
  <exec_depend>mmr_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
