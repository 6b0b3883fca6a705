"""MuJoCo simulation of a Franka Research 3 with a touch probe, and its ROS node."""
