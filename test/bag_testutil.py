"""Shared helpers of the bag tests (test_bag_*.py): ROS domain, synthetic bags, probes, subprocesses.

The test process's own ROS domain and localhost-only discovery come from conftest.py;
subprocesses inherit both through the environment.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from multigait_control.bags.types import NS, STAMP_KEY, cdr_stamp_ns, make_qos, serialize, typestore
from multigait_control.bags.writer import BagWriter
from multigait_control.core.process_env import project_env
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import GaitCommand, encode_gait_command

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable
WALL0 = 1_797_000_000 * NS  #: wall-clock origin (ns) of the synthetic bags' receive timestamps
RELIABLE_VOLATILE = [make_qos(1, 2, 1, 50)]


# ------------------------------------------------------------------ rosbags message builders
def _t():
    return typestore().types


def stamp(t_ns: int):
    return _t()["builtin_interfaces/msg/Time"](sec=int(t_ns // NS), nanosec=int(t_ns % NS))


def header(t_ns: int, frame: str = ""):
    return _t()["std_msgs/msg/Header"](stamp=stamp(t_ns), frame_id=frame)


def joint_state(t_ns: int, q, qd, tau) -> bytes:
    m = _t()["sensor_msgs/msg/JointState"](header=header(t_ns), name=list(robot.JOINT_NAMES),
                                            position=np.asarray(q, float), velocity=np.asarray(qd, float),
                                            effort=np.asarray(tau, float))
    return serialize(m, "sensor_msgs/msg/JointState")


def odometry(t_ns: int, v) -> bytes:
    T = _t()
    v3 = T["geometry_msgs/msg/Vector3"]
    m = T["nav_msgs/msg/Odometry"](
        header=header(t_ns, "odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.3),
                                             orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0,
                                                                                           w=1.0)),
            covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=v3(x=v[0], y=v[1], z=0.0), angular=v3(x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))
    return serialize(m, "nav_msgs/msg/Odometry")


def twist(vx: float, vy: float = 0.0, wz: float = 0.0) -> bytes:
    T = _t()
    v3 = T["geometry_msgs/msg/Vector3"]
    return serialize(T["geometry_msgs/msg/Twist"](linear=v3(x=vx, y=vy, z=0.0), angular=v3(x=0.0, y=0.0, z=wz)),
                     "geometry_msgs/msg/Twist")


def twist_stamped(t_ns: int, vx: float, vy: float = 0.0, wz: float = 0.0) -> bytes:
    T = _t()
    v3 = T["geometry_msgs/msg/Vector3"]
    tw = T["geometry_msgs/msg/Twist"](linear=v3(x=vx, y=vy, z=0.0), angular=v3(x=0.0, y=0.0, z=wz))
    return serialize(T["geometry_msgs/msg/TwistStamped"](header=header(t_ns), twist=tw),
                     "geometry_msgs/msg/TwistStamped")


def clock(t_ns: int) -> bytes:
    return serialize(_t()["rosgraph_msgs/msg/Clock"](clock=stamp(t_ns)), "rosgraph_msgs/msg/Clock")


def gait_command(gait: str, frequency: float | None = None) -> bytes:
    T = _t()
    labels, sizes, data = encode_gait_command(GaitCommand.for_gait(gait, frequency))
    dims = [T["std_msgs/msg/MultiArrayDimension"](label=lab, size=int(s), stride=int(s)) for lab, s in
            zip(labels, sizes)]
    m = T["std_msgs/msg/Float32MultiArray"](layout=T["std_msgs/msg/MultiArrayLayout"](dim=dims, data_offset=0),
                                            data=np.asarray(data, np.float32))
    return serialize(m, "std_msgs/msg/Float32MultiArray")


# ------------------------------------------------------------------ synthetic run with known answers
#: Known answers of ``write_synthetic_run`` (see its docstring).
SYNTH = {
    "transitions": [(2.0, "gait", "walk", "trot"), (4.0, "frequency", "trot", "trot")],
    "ratio_0": 3.0 / 1.5, "ratio_0_hip": 3.0 / 0.5, "ratio_0_thigh": 0.5 / 1.5, "ratio_1": 1.0,
    "cot_0": 12 * 0.5 * 2.0 / (robot.NOMINAL_MASS * robot.GRAVITY * 0.5),
    "rmse_0": 0.05, "rmse_1": 0.1,
}


def write_synthetic_run(path: Path, with_clock: bool = True, sim_stamps: bool = False) -> Path:
    """A 6 s run with two switches whose analysis is known by hand (``SYNTH``).

    Sim time 0..6 s; /joint_states and /odom at 500 Hz, /gait_command at 5 Hz, /cmd_vel at 10 Hz,
    /clock at 250 Hz. Gait: walk (nominal) before 2 s, trot (nominal) in [2, 4), trot at 2.4 Hz
    after 4 s. Joint velocities: 0.5 rad/s on every joint before 2 s (torque 2 N m: 12 W), then
    0.5 sin(2 pi t) except one spike of 3.0 (FR_hip) at 2.5 s and -1.5 (FL_thigh) at 3.5 s, so
    the switch at 2 s has ratio 3.0 / 1.5 = 2 (hips 6, thighs 1/3) and the one at 4 s ratio 1.
    /odom body velocity (0.3, 0.4) before 2 s (speed 0.5: CoT 12 / (m g 0.5)), then (0.6, 0);
    /cmd_vel 0.25 before 2 s, 0.5 after: RMSE 0.05 and 0.1. Receive timestamps are WALL0 plus
    the sim time plus 0.3 ms (0.1 ms for /clock), so headerless messages map to their sim time.
    """
    msgs = []
    lat, clat = 300_000, 100_000

    def at(t_s: float) -> int:
        return int(round(t_s * NS))

    for k in range(3001):
        t = k * 0.002
        if t < 2.0:
            qd, tau = np.full(12, 0.5), np.full(12, 2.0)
        else:
            qd, tau = np.full(12, 0.5 * np.sin(2 * np.pi * t)), np.full(12, 1.0)
            if k == 1250:
                qd[0] = 3.0
            if k == 1750:
                qd[4] = -1.5
        msgs.append((topics.JOINT_STATES, at(t), lat, joint_state(at(t), robot.DEFAULT_JOINT_POS, qd, tau)))
        v = (0.3, 0.4) if t < 2.0 else (0.6, 0.0)
        msgs.append((topics.ODOM, at(t), lat, odometry(at(t), v)))
        if with_clock and k % 2 == 0:
            msgs.append((topics.CLOCK, at(t), clat, clock(at(t))))
        if k % 100 == 0:
            gait = ("walk", None) if t < 2.0 else ("trot", None) if t < 4.0 else ("trot", 2.4)
            msgs.append((topics.GAIT_COMMAND, at(t), lat, gait_command(*gait)))
        if k % 50 == 0:
            msgs.append((topics.CMD_VEL, at(t), lat, twist(0.25 if t < 2.0 else 0.5)))
    msgs.sort(key=lambda m: (m[1] + m[2], m[0]))
    custom = {STAMP_KEY: "sim" if sim_stamps else "receive"}
    with BagWriter(path, custom_data=custom) as w:
        for topic in dict.fromkeys(m[0] for m in msgs):
            w.add_topic(topic, topics.TOPIC_TYPES[topic], RELIABLE_VOLATILE)
        for topic, t, latency, data in msgs:
            w.write(topic, t if sim_stamps else WALL0 + t + latency, data)
    return path


def write_topic_bag(path: Path, topic_msgs: dict[str, list[tuple[int, bytes]]], types: dict[str, str] | None = None,
                    storage: str = "mcap") -> Path:
    """A bag with the given {topic: [(t_ns, cdr), ...]} (types from topics.TOPIC_TYPES unless given)."""
    types = types or {}
    with BagWriter(path, storage) as w:
        for topic in topic_msgs:
            w.add_topic(topic, types.get(topic, topics.TOPIC_TYPES.get(topic)), RELIABLE_VOLATILE)
        for topic, t, data in sorted(((tp, t, d) for tp, ms in topic_msgs.items() for t, d in ms),
                                     key=lambda x: x[1]):
            w.write(topic, t, data)
    return path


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
