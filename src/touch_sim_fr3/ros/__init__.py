"""The sim's ROS node (everything else in touch_sim_fr3 is ROS-free)."""
