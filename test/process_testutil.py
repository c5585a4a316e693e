"""Process and probe helpers of the ROS tests: start, stop and read a ``python -m`` child, an
in-process rclpy probe, a busy-wait pacer.

The test process's own ROS domain and localhost-only discovery come from conftest.py;
subprocesses inherit both through the environment (``env``).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from multigait_control.bags.types import cdr_stamp_ns
from multigait_control.core.process_env import project_env
from multigait_msgs_py import topics

PY = sys.executable


# ------------------------------------------------------------------ processes
def env() -> dict:
    e = project_env()
    e["PYTHONUNBUFFERED"] = "1"
    return e


STARTED: list[subprocess.Popen] = []


def start(args: list[str], cwd: Path | None = None, **kw) -> subprocess.Popen:
    """Start ``python -m ...`` (args after the interpreter) with stdout/stderr captured; see ``kill_started``."""
    p = subprocess.Popen([PY, *args], cwd=cwd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, **kw)
    STARTED.append(p)
    return p


def kill_started() -> None:
    """Kill what ``start`` started and is still running: a failed test must not leave a node on the domain."""
    while STARTED:
        p = STARTED.pop()
        if p.poll() is None:
            p.kill()
            p.communicate()


def run_cli(args: list[str], timeout: float = 60.0, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([PY, *args], cwd=cwd, env=env(), capture_output=True, text=True, timeout=timeout)


def stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 30.0) -> tuple[int, str, str]:
    """Send ``sig``, wait, return (returncode, stdout, stderr); kills it (and fails loudly) if it hangs."""
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)  # nodes (rosutil.run_node) print their threads' stacks
        try:
            out, err = proc.communicate(timeout=3.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
        raise AssertionError(f"process {proc.args} did not stop after {sig}: {err[-6000:]}") from None
    # a line that wait_for_line had begun reading belongs to what follows
    return proc.returncode, out, proc.__dict__.pop("partial_line", b"").decode(errors="replace") + err


def wait_for_line(proc: subprocess.Popen, needle: str, timeout: float = 60.0) -> list[str]:
    """Wait until a stderr line of ``proc`` contains ``needle`` (lines read earlier count too).

    Reads the pipe's file descriptor directly: a buffered ``readline`` after ``select`` would pull a
    burst of lines into Python's buffer and return one, and ``select`` on the descriptor then never
    reports the rest (the test waited its full timeout for a line already received).
    """
    import selectors

    seen = proc.__dict__.setdefault("seen_lines", [])
    if any(needle in line for line in seen):
        return seen
    fd = proc.stderr.fileno()
    sel = selectors.DefaultSelector()
    sel.register(fd, selectors.EVENT_READ)
    t_end = time.monotonic() + timeout
    try:
        while time.monotonic() < t_end:
            if sel.select(timeout=0.2):
                chunk = os.read(fd, 65536)
                if chunk:
                    if _take_lines(proc, chunk, needle):
                        return seen
                    continue
            if proc.poll() is not None:
                if _take_lines(proc, b"".join(iter(lambda: os.read(fd, 65536), b"")) + b"\n", needle):
                    return seen  # its last words (a final line without newline counts too)
                raise AssertionError(f"{proc.args} exited {proc.returncode} before {needle!r}: "
                                     f"{''.join(seen)[-3000:]}")
    finally:
        sel.close()
    raise AssertionError(f"no {needle!r} from {proc.args} in {timeout} s: {''.join(seen)[-3000:]}")


def saw_line(proc: subprocess.Popen, needle: str) -> bool:
    """Whether a stderr line of ``proc`` read so far contains ``needle``; reads what is pending, never waits
    (for an ``until`` condition of ``RosSide.spin_for``, which must keep spinning the test's own node)."""
    import selectors

    seen = proc.__dict__.setdefault("seen_lines", [])
    if any(needle in line for line in seen):
        return True
    fd = proc.stderr.fileno()
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while sel.select(timeout=0):
            chunk = os.read(fd, 65536)
            if not chunk:
                return False
            if _take_lines(proc, chunk, needle):
                return True
    return False


def _take_lines(proc: subprocess.Popen, chunk: bytes, needle: str) -> bool:
    """Split ``chunk`` into the process's complete stderr lines (the tail waits for its newline);
    True if one of the new lines contains ``needle``."""
    data = proc.__dict__.get("partial_line", b"") + chunk
    *lines, proc.__dict__["partial_line"] = data.split(b"\n")
    new = [line.decode(errors="replace") + "\n" for line in lines]
    proc.__dict__["seen_lines"].extend(new)
    return any(needle in line for line in new)


# ------------------------------------------------------------------ in-process ROS probe
class RosSide:
    """An rclpy context and node of the test process (its own context, shut down by ``close``)."""

    def __init__(self, name: str = "bag_test"):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.probes: dict[str, list[tuple[int, int, bytes]]] = {}

    def probe(self, topic: str, msgtype_cls, qos) -> list[tuple[int, int, bytes]]:
        """Raw subscription storing (header stamp ns or -1, middleware receive time ns, cdr) per message.

        It drains its queue in one callback (the executor takes one message per wait, too slow for
        1 kHz on a busy machine) and keeps a deep history so that nothing is overwritten.
        """
        from multigait_control.bags.types import header_first

        got: list[tuple[int, int, bytes]] = []
        has_stamp = header_first(topics.TOPIC_TYPES.get(topic, ""))

        def keep(data, info):
            got.append((cdr_stamp_ns(data) if has_stamp else -1, info["received_timestamp"], data))

        def cb(data, info):
            keep(data, info)
            while True:
                with sub.handle:
                    r = sub.handle.take_message(sub.msg_type, True)
                if r is None:
                    return
                keep(*r)

        sub = self.node.create_subscription(msgtype_cls, topic, cb, qos, raw=True)
        self.probes[topic] = got
        return got

    def spin_for(self, seconds: float, until=None) -> None:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            self.executor.spin_once(timeout_sec=0.01)
            if until is not None and until():
                return

    def wait_matched(self, pub, n: int = 1, timeout: float = 20.0, settle: float = 1.0) -> None:
        """Wait for ``n`` subscribers on ``pub``, then ``settle`` s more: the publisher sees the match
        before the subscriber's side accepts its samples, and volatile samples sent in between are lost."""
        t_end = time.monotonic() + timeout
        while pub.get_subscription_count() < n:
            if time.monotonic() > t_end:
                raise AssertionError(f"no subscriber matched {pub.topic_name} in {timeout} s")
            time.sleep(0.02)
        time.sleep(settle)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def pace(t0: float, k: int, period: float) -> None:
    """Busy-wait until ``t0 + k * period`` (perf_counter seconds)."""
    target = t0 + k * period
    while True:
        left = target - time.perf_counter()
        if left <= 0:
            return
        if left > 0.002:
            time.sleep(left - 0.0015)
