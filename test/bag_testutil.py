"""Shared helpers of the bag tests (test_bag_*.py): synthetic messages and bags; the process
and probe helpers of process_testutil, which the tests reach as ``bt.<name>`` too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from process_testutil import (  # noqa: F401 (bt.start, bt.stop, ...)
    PY,
    RosSide,
    env,
    kill_started,
    pace,
    run_cli,
    saw_line,
    start,
    stop,
    wait_for_line,
)

from multigait_control.bags.types import NS, STAMP_KEY, make_qos, serialize, typestore
from multigait_control.bags.writer import BagWriter
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import GaitCommand, encode_gait_command

REPO = Path(__file__).resolve().parents[1]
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
