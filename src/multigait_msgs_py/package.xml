<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>multigait_msgs_py</name>
  <version>0.1.0</version>
  <description>Pure-Python message layer of multigait: gait table (Table 4), /gait_command and labelled-array codecs over std_msgs, topic names, QoS profiles, robot constants.</description>
  <maintainer email="multigait@example.org">multigait developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
