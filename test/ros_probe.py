"""A test-side ROS node that records what the stack publishes (stamps, wall receipt times, payloads)."""

from __future__ import annotations

import threading
import time
from collections import defaultdict

import numpy as np

from multigait_msgs_py import topics
from multigait_msgs_py.rosutil import SpinningNode, stamp_to_sec


class Probe:
    def __init__(self, name: str = "probe"):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float32MultiArray

        self._spinner = SpinningNode(name)
        self.node = self._spinner.node
        self.lock = threading.Lock()
        self.msgs = defaultdict(list)  # topic -> [(wall, stamp_or_None, msg)]
        deep = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        self.node.create_subscription(JointState, topics.JOINT_STATES, self._cb(topics.JOINT_STATES), deep)
        self.node.create_subscription(JointState, topics.JOINT_COMMAND, self._cb(topics.JOINT_COMMAND), deep)
        self.node.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, self._cb(topics.GAIT_COMMAND),
                                      topics.gait_qos(depth=50))
        self.node.create_subscription(Odometry, topics.ODOM, self._cb(topics.ODOM), deep)
        # the lock-step stack's listeners take /cmd_vel_applied and /cmd_vel_stamped (StackConfig.wait_subscribers)
        self.node.create_subscription(TwistStamped, topics.CMD_VEL_APPLIED, self._cb(topics.CMD_VEL_APPLIED), deep)
        self.node.create_subscription(TwistStamped, topics.CMD_VEL_STAMPED, self._cb(topics.CMD_VEL_STAMPED), deep)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._cb(topics.DIAGNOSTICS), 50)
        self.cmd_pub = self.node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
        self.gait_pub = self.node.create_publisher(Float32MultiArray, topics.GAIT_COMMAND, topics.gait_qos())
        self._spinner.start()

    def _cb(self, topic):
        def cb(msg):
            stamp = stamp_to_sec(msg.header.stamp) if hasattr(msg, "header") else None
            with self.lock:
                self.msgs[topic].append((time.monotonic(), stamp, msg))
        return cb

    def get(self, topic):
        with self.lock:
            return list(self.msgs[topic])

    def clear(self):
        with self.lock:
            self.msgs.clear()

    def take(self, topic):
        """What ``topic`` received so far, and clear everything, in one step: a message that the
        spinner appends between a ``get`` and a ``clear`` would be in neither."""
        with self.lock:
            got = list(self.msgs[topic])
            self.msgs.clear()
        return got

    def wait_for(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return
            time.sleep(0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def latest_stamp(self, topic=topics.JOINT_STATES) -> float:
        m = self.get(topic)
        return m[-1][1] if m else -1.0

    def send_cmd_vel(self, vx: float, wz: float = 0.0):
        from geometry_msgs.msg import Twist

        t = Twist()
        t.linear.x, t.angular.z = float(vx), float(wz)
        self.cmd_pub.publish(t)

    def close(self):
        self._spinner.close()


def standing_state(stamp):
    """(Imu, JointState) of a robot standing upright in the nominal pose, both stamped ``stamp``
    (builtin_interfaces/Time), for feeding a policy node without a simulator."""
    from sensor_msgs.msg import Imu, JointState

    from multigait_msgs_py import robot

    imu = Imu()
    imu.header.stamp = stamp
    imu.orientation.w = 1.0
    js = JointState()
    js.header.stamp = stamp
    js.name = list(robot.JOINT_NAMES)
    js.position = robot.DEFAULT_JOINT_POS.tolist()
    js.velocity = [0.0] * 12
    js.effort = [0.0] * 12
    return imu, js


# What the probe received, read without the probe's own delays: a probe that was not scheduled
# for a while (a whole-process stall of 0.74 s was seen beside a training) gets its backlog in
# one burst, so the receipt times near a stall are late by up to the stall.

def least_delayed(entries, lo, hi):
    """Of the stamped entries received in wall time [lo, hi], the one with the least wall - stamp:
    the probe got it soonest after it was sent."""
    return min((e for e in entries if lo <= e[0] <= hi), key=lambda e: e[0] - e[1])


def sim_window(entries, edge_s=1.0):
    """The least-delayed stamped entries of the first and the last ``edge_s`` of wall time."""
    w0, w1 = entries[0][0], entries[-1][0]
    return least_delayed(entries, w0, w0 + edge_s), least_delayed(entries, w1 - edge_s, w1)


def stamped_rate(entries, a, b):
    """Messages per wall second whose stamps lie between those of entries ``a`` and ``b``."""
    n = sum(1 for e in entries if a[1] <= e[1] <= b[1])
    return (n - 1) / (b[0] - a[0])


def median_rate(entries):
    """Messages per wall second of a periodic, unstamped stream: 1 / the median gap between
    receipts. A stall adds one long gap and a few near 0, which move the median little; the
    first and last receipt times, which a late burst moves by up to the stall, are not used."""
    t = np.array([e[0] for e in entries])
    return 1.0 / float(np.median(np.diff(t)))


def received_between(entries, a, b):
    """How many entries arrived in wall time (``a[0]``, ``b[0]``], ``a`` and ``b`` being
    least-delayed stamped entries of another stream (the probe had no backlog at either)."""
    return sum(1 for e in entries if a[0] < e[0] <= b[0])
