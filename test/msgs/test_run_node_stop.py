"""run_node: an error raised while rclpy's signal thread shuts the context down is a normal stop;
any other error still fails the node."""

import subprocess
import sys

SCRIPT = """
import sys, threading
import rclpy
from multigait_msgs_py.rosutil import run_node

class Shell:
    def __init__(self, node, params):
        pass
    def start(self):
        if sys.argv[1] == "shutdown":
            # what the signal thread does, a moment after the failing call
            threading.Timer(0.2, rclpy.shutdown).start()
        raise RuntimeError("Unable to convert call argument '0' to Python object")

sys.exit(run_node("run_node_stop_test", Shell, {}))
"""


def _run(mode):
    return subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=60)


def test_an_error_during_the_signal_shutdown_is_a_clean_stop():
    r = _run("shutdown")
    assert r.returncode == 0, r.stderr
    assert "stopped by a signal during a callback" in r.stderr


def test_an_error_without_a_shutdown_still_fails_the_node():
    r = _run("error")
    assert r.returncode == 1
    assert "RuntimeError" in r.stderr
