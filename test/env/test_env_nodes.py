"""The node console scripts start, join the ROS graph under their documented names, and exit
cleanly (status 0, no traceback) on SIGINT and on SIGTERM."""

import os
import signal
import subprocess
import sys

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

BIN = os.path.dirname(sys.executable)  # the venv's bin/: where pip put the console scripts
START_TIMEOUT = 60.0  # s: the sim node loads MuJoCo; the machine is shared


@pytest.mark.parametrize("script", ["localizer_node", "sim_node"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_node_starts_and_exits_cleanly_on_signal(script, sig, ros_env, rclpy_context, spin_until):
    exe = os.path.join(BIN, script)
    assert os.access(exe, os.X_OK), f"{exe} missing: run scripts/setup.sh"
    proc = subprocess.Popen(
        [exe], env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    observer = rclpy.create_node("node_observer", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(observer)
    try:
        up = spin_until(
            executor,
            lambda: script in observer.get_node_names() or proc.poll() is not None,
            START_TIMEOUT,
        )
        assert proc.poll() is None, (
            f"{script} exited early ({proc.returncode}):\n{proc.communicate(timeout=5)[1]}"
        )
        assert up, f"{script} did not appear in the ROS graph within {START_TIMEOUT} s"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, f"{script} exited {proc.returncode} on {sig.name}:\n{err}"
        assert "Traceback" not in err + out, err + out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        executor.shutdown()
        observer.destroy_node()
