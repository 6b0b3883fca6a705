"""Touch localization: ROS-free core library (maps, methods, benchmark) and the localizer node."""

__version__ = "0.1.0"
