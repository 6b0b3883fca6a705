"""The guarded touch, written once: a ROS-free state machine over a small robot interface.

``robot.ToolRobot`` is what it needs of a robot; ``guarded_touch.GuardedTouch`` runs the
paper's touch (Sec. 2) and ``sweep.run_sweep`` the pressed slide of the continuous spiral
(Sec. 3.4). The MuJoCo sim runs it in-process (touch_sim_fr3.touch_robot); the
``touch_executor`` node runs it over a real robot's ROS topics (touch_localizer.ros).
"""

from touch_localizer.executor.motion import MotionConfig

__all__ = ["MotionConfig"]
