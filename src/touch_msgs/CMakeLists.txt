cmake_minimum_required(VERSION 3.21)
project(touch_msgs C CXX)

# The ROS 2 wheels from PyPI export include paths of their build machine
# (/opt/python/...); this module repoints them at this machine's Python and
# NumPy at the end of configure. It does nothing on an apt-installed ROS 2.
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/touch_msgs_fix_wheel_includes.cmake)

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ProbeTarget.msg"
  "msg/Contact.msg"
  "msg/SearchState.msg"
  "msg/ForceTrace.msg"
  "action/Localize.action"
  "action/Insert.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
