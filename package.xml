<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pkm_dynamics</name>
  <version>0.1.0</version>
  <description>Symbolic inverse dynamics of parallel kinematic machines from a robot definition, with a ROS 2 node that streams feedforward actuator efforts, its interfaces (pkm_dynamics/msg/PlatformState, pkm_dynamics/srv/EvaluateInverseDynamics, pkm_dynamics/srv/RegenerateModel), a URDF export and a viewer.</description>
  <maintainer email="dev@example.com">pkm_dynamics developers</maintainer>
  <license>Apache-2.0</license>

  <url type="website">https://github.com/pkm-dynamics/pkm_dynamics</url>
  <url type="repository">https://github.com/pkm-dynamics/pkm_dynamics.git</url>
  <url type="bugtracker">https://github.com/pkm-dynamics/pkm_dynamics/issues</url>

  <!-- One ament_cmake package: it generates the interfaces from msg_schemas/ and installs the
       Python library (CMakeLists.txt says why). Every key below is a Jazzy rosdistro package or a
       rosdep key of rosdistro's rosdep/python.yaml / base.yaml (test/ros/test_packaging.py). -->
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>ament_cmake_python</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>rosgraph_msgs</exec_depend>  <!-- pkm_dynamics_sim: /clock -->
  <exec_depend>std_srvs</exec_depend>  <!-- pkm_dynamics_sim: ~/reset -->

  <exec_depend>rosidl_default_runtime</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-sympy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-pandas</exec_depend>  <!-- sweep, sweep-plot -->
  <exec_depend>python3-tqdm</exec_depend>  <!-- sweep progress -->
  <exec_depend>python3-scipy</exec_depend>  <!-- excite, identify (filters, optimiser) -->
  <!-- Optional features whose Python packages have only pip rosdep keys (bloom refuses those), so
       they are not declared here; without them the feature fails with one line naming the pip
       requirement (pkm_dynamics/core/optional.py, README "Optional features"):
       MCAP bags (make-bag, replay, plot, sim-plot, the node's recorder): mcap-ros2-support;
       sweep with workers or a scheduler: dask[distributed];
       the physically consistent identification (a semidefinite program): cvxpy with clarabel/scs. -->
  <!-- The generated C evaluator is compiled at run time (gcc/cc). rosdep has no plain gcc key;
       g++-static maps to g++ on Debian/Ubuntu (which pulls gcc), gcc on Arch, gcc-c++ on
       Fedora/RHEL/openSUSE. Without a compiler the library falls back to its NumPy module. -->
  <exec_depend>g++-static</exec_depend>

  <test_depend>ament_cmake_pytest</test_depend>
  <test_depend>ament_cmake_flake8</test_depend>
  <test_depend>ament_cmake_pep257</test_depend>
  <test_depend>pinocchio</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- The tests that also need pip-only packages (yourdfpy, rosbags, mujoco, mcap) get them from
       requirements.txt and skip without them. -->

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
