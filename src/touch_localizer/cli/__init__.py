"""The ROS-free console scripts: touch-map, touch-bench, touch-replay."""
