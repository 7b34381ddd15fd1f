# crimp_twin_interfaces: the Crimp action, Float64Stamped and InjectFault, built by rosidl.
cmake_minimum_required(VERSION 3.20)
project(crimp_twin_interfaces NONE)

# C and C++ for the generated type support libraries
enable_language(C CXX)
if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()

# Installed libraries find the libraries they link to (this package's own, and those of
# the ROS 2 underlay, a distribution install or a venv of the ROS 2 wheels) without
# LD_LIBRARY_PATH: a Python process can import the action type after only adding the
# install tree to its path.
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/../lib;$ORIGIN/../../..")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "action/Crimp.action"
  "msg/Float64Stamped.msg"
  "srv/InjectFault.srv"
  DEPENDENCIES action_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
