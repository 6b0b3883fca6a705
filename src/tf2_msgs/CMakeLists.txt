cmake_minimum_required(VERSION 3.21)
project(tf2_msgs C CXX)

# tf2_msgs/msg/TFMessage only, with the definition of ROS 2 Jazzy's tf2_msgs (geometry2), so
# its type hash and wire format are the same: /tf and /tf_static interoperate with any ROS 2
# node and viewer. PyPI's ROS 2 wheels have no tf2_msgs; scripts/setup.sh builds this package
# only where no tf2_msgs is installed (an apt-installed ROS 2 has the real one).
include(${CMAKE_CURRENT_SOURCE_DIR}/../touch_msgs/cmake/touch_msgs_fix_wheel_includes.cmake)

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
