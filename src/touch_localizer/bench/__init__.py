"""Touch-oracle benchmark: the oracle, the trial runner, bounds and plots (ROS-free)."""
