"""run_node: an error raised while rclpy's signal thread shuts the context down is a normal stop;
any other error still fails the node; a stuck teardown ends the process; SIGUSR1 dumps stacks."""

import subprocess
import sys

SCRIPT = """
import sys, threading
import rclpy
from multigait_msgs_py import rosutil
from multigait_msgs_py.rosutil import run_node

class Shell:
    def __init__(self, node, params):
        pass
    def start(self):
        if sys.argv[1] == "spin":
            print("spinning", flush=True)
            return
        if sys.argv[1] == "stuck":
            rosutil.TEARDOWN_LIMIT_S = 0.5
            raise KeyboardInterrupt
        if sys.argv[1] == "shutdown":
            # what the signal thread does, a moment after the failing call
            threading.Timer(0.2, rclpy.shutdown).start()
        raise RuntimeError("Unable to convert call argument '0' to Python object")

    def stop(self):
        if sys.argv[1] == "stuck":
            threading.Event().wait(30)  # a teardown that never returns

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


def test_a_stuck_teardown_ends_the_process_with_its_stacks():
    r = _run("stuck")
    assert r.returncode == 1, r.stderr
    assert "teardown did not finish within 0.5 s" in r.stderr
    assert "in stop" in r.stderr  # the stuck frame, from faulthandler


def test_sigusr1_prints_the_stacks_and_the_node_runs_on():
    import signal
    import time

    p = subprocess.Popen([sys.executable, "-c", SCRIPT, "spin"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "spinning"
        p.send_signal(signal.SIGUSR1)
        time.sleep(1.0)
        assert p.poll() is None
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "Current thread" in err or "Thread 0x" in err, err
