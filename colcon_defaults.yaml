# colcon reads this file from the directory it runs in. With this repository as
# the workspace (cd <repo>; colcon build), colcon would otherwise find only the
# root package: it does not look inside a folder that is itself a package.
build:
  base-paths: [".", "src/touch_msgs"]
test:
  base-paths: [".", "src/touch_msgs"]
list:
  base-paths: [".", "src/touch_msgs"]
