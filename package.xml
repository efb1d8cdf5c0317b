<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pkm_dynamics</name>
  <version>0.1.0</version>
  <description>Symbolic inverse dynamics of parallel kinematic machines from a robot definition, with a ROS 2 node that streams feedforward actuator efforts.</description>
  <maintainer email="dev@example.com">pkm_dynamics developers</maintainer>
  <license>Apache-2.0</license>

  <depend>rclpy</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>pkm_dynamics_interfaces</depend>
  <depend>rosgraph_msgs</depend>  <!-- pkm_dynamics_sim: /clock -->
  <depend>std_srvs</depend>  <!-- pkm_dynamics_sim: ~/reset -->

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-sympy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
