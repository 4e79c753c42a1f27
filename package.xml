<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- Copyright 2026 The frogleg_ros Authors. SPDX-License-Identifier: Apache-2.0 -->
<package format="3">
  <name>frogleg_ros</name>
  <version>0.6.0</version>
  <description>
    Pose-dependent vibration compensation for frog-legged wafer-handling robots: the radial
    dynamics model (pose-dependent inertia, magnetic-coupling stiffness and damping), its
    identification, and an LTV filtered B-spline feedforward, as a ROS 2 node suite with a
    simulated plant, MCAP recording and replay.
  </description>
  <maintainer email="maintainers@users.noreply.froglegros.example">The frogleg_ros Authors</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- ruckig and mcap have no rosdep keys: pip installs them from setup.py install_requires. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
