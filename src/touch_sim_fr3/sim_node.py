"""FR3 simulation node (PLACEHOLDER from issue 2; issue 4 replaces it).

Starts, says it is a placeholder, spins until SIGINT/SIGTERM, exits 0.
Proves that the console script, rclpy and the touch_msgs types work.
"""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from touch_msgs.msg import Contact, ProbeTarget  # noqa: F401  (proves the interfaces are installed)


def main(args=None):
    rclpy.init(args=args)
    node = Node('sim_node')
    node.get_logger().info('sim_node placeholder started (the MuJoCo FR3 simulation arrives with issue 4)')
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
