"""Touch localization: ROS-free core library (maps, methods, benchmark) and the localizer node."""
