"""Localizer node (PLACEHOLDER from issue 2; issue 5 replaces it).

Starts, logs that it is a placeholder, spins until SIGINT or SIGTERM, exits 0.
Proves that the console script, rclpy and the touch_msgs types work.

Why own signal handlers instead of rclpy's: with rclpy's default handlers a signal that
arrives while the node or the executor is still being constructed escapes as a
KeyboardInterrupt (or leaves a half-built executor), so a quick Ctrl-C or SIGTERM right
after start printed a traceback or hung. Here the handlers only set an event; the
executor spins in short slices and the loop ends when the event is set.
"""
import signal
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from touch_msgs.action import Localize  # noqa: F401  (proves the interfaces are installed)

SPIN_SLICE = 0.1  # s: longest delay between a signal and the start of the shutdown


def main(args=None):
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = Node('localizer_node')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.get_logger().info('localizer_node placeholder started (the localizer arrives with issue 5)')
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_SLICE)
        node.get_logger().info('localizer_node placeholder: stopping')
    except ExternalShutdownException:
        pass  # the context was shut down from elsewhere: a normal stop
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
