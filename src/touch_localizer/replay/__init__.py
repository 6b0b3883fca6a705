"""Reading MCAP recordings, per-touch summaries (ROS-free: no rclpy, no message packages)."""
