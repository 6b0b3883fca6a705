# colcon reads this file from the directory it runs in. With this repository as
# the workspace (cd <repo>; colcon build), colcon would otherwise find only the
# root package: it does not look inside a folder that is itself a package.
# src/tf2_msgs is left out on purpose: a ROS 2 install has tf2_msgs (package.xml's
# exec_depend; rosdep installs it), and building our copy would overlay it; where ROS 2 comes
# from PyPI's wheels, which lack it, scripts/setup.sh builds src/tf2_msgs into the venv.
build:
  base-paths: [".", "src/touch_msgs"]
test:
  base-paths: [".", "src/touch_msgs"]
list:
  base-paths: [".", "src/touch_msgs"]
