<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crimp_twin_interfaces</name>
  <version>0.1.0</version>
  <description>
    Interfaces of the crimp_twin digital twin: the Crimp action a robot cell uses to run one
    crimp (goal: connector, optional voltage and cutoff set point; feedback: state,
    pressure, ram position, elapsed time; result: success, reason, energy, crimp time, peak
    pressure, final ram position), and Float64Stamped for its stamped current and energy.
  </description>
  <maintainer email="crimp-twin@example.com">crimp_twin maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
