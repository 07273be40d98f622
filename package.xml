<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>robotctl_ros</name>
  <version>0.1.0</version>
  <description>Robot-manipulator control laws from papers (sliding mode, fuzzy, RBF, impedance) run as ROS 2 control loops against a simulated plant or hardware, offline, in lockstep or in realtime.</description>
  <maintainer email="maintainers@robotctl.dev">robotctl_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- every third-party import of robotctl_ros/ and plant_sim/, by its rosdep key
       (test_package_xml.py derives the imports from the code and checks this list) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sqlalchemy</exec_depend>
  <!-- the optional MuJoCo plant engine (extra [mujoco]); a pip key: on Ubuntu 24.04 run rosdep
       with PIP_BREAK_SYSTEM_PACKAGES=1 -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- pip only (rosdep has no key): foxglove-sdk (the live view), pyarrow (robotctl sweep),
       distributed (the Dask engine of robotctl sweep and tune), optuna (robotctl tune) -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
