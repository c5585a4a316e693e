<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>multigait_control</name>
  <version>0.1.0</version>
  <description>multigait control: gait phase generator, observation builder, TorchScript gait policy runner, learned and FSM gait selectors, teleop, bring-up, offline training and evaluation.</description>
  <maintainer email="multigait@example.org">multigait developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>multigait_msgs_py</exec_depend>
  <exec_depend>multigait_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- PyTorch, rsl-rl-lib and rosbags come from pip: pip install torch==2.13.0 rsl-rl-lib==5.5.1 rosbags -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
