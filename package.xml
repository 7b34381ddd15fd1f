<?xml version="1.0"?>
<package format="3">
  <name>crimp_twin</name>
  <version>0.1.0</version>
  <description>
    Digital twin of a battery electrohydraulic crimping tool: a lumped-parameter model of
    motor, gear train, pump, check valve, cylinder, fluid, load and electronics, with an rclpy
    node and command-line tools for simulation, parameter sweeps and validation.
  </description>
  <maintainer email="crimp-twin@example.com">crimp_twin maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the node and its messages (ROS packages: from the distribution, never from pip) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- the ~/crimp action and the stamped streams (crimp_twin_interfaces/, in this repo) -->
  <exec_depend>crimp_twin_interfaces</exec_depend>
  <!-- launch/sim.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <!-- the Python libraries of the model and the tools (also install_requires in setup.py) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend version_gte="0.10" version_lt="0.12">python3-rosbags-pip</exec_depend>
  <!-- the mcap library comes with the one rosdep key of it (a pip rule), and zstandard and
       lz4 (MCAP chunk compression) with mcap, unbounded: rosdistro has no key of either
       (test/data/rosdep/kilted.yaml), so their bounds are setup.py's and
       requirements.txt's only -->
  <exec_depend version_gte="0.5" version_lt="0.7">mcap-ros2-support</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- dask and distributed (sweep and optimize on several cores or a cluster) have no rosdep
       key: they are the optional pip extra crimp_twin[dask] (setup.py, README) -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-setuptools</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
