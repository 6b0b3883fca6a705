"""Everything that imports ROS: the localizer node, its client, the recorder, message
conversion, the fake robot and the end-to-end tools. Nothing outside a ``ros`` package
imports rclpy or a message package (test/test_layers.py)."""
