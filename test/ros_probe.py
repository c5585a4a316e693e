"""A test-side ROS node that records what the stack publishes (stamps, wall receipt times, payloads)."""

from __future__ import annotations

import threading
import time
from collections import defaultdict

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
