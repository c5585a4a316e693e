"""Keyboard teleop on /cmd_vel (teleop_twist_keyboard is not on PyPI).

Keys: w / s  forward speed +/- 0.1 m/s     a / d  yaw rate +/- 0.1 rad/s
      space  stop                           q      quit
Publishes at 10 Hz (wall clock) so the stack never sees a stale command while it runs.
The status line shows the command beside what the robot does: the gait in force and its
frequency, the measured forward speed and the CoT over the last second of sim time, and a
warning when /odom is stale or the sim or the policy node is in its stance
(multigait_control.core.status).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from multigait_msgs_py.gait_table import SPEED_MAX

HELP = __doc__.split("\n\n", 1)[1]


@dataclass
class TeleopState:
    """Command being built from key presses: vx (m/s), wz (rad/s)."""

    vx: float = 0.0
    wz: float = 0.0
    step_v: float = 0.1
    step_w: float = 0.1
    max_wz: float = 0.5

    def apply(self, key: str) -> bool:
        """Update from one key; False means quit."""
        if key == "w":
            self.vx = min(self.vx + self.step_v, SPEED_MAX)
        elif key == "s":
            self.vx = max(self.vx - self.step_v, 0.0)
        elif key == "a":
            self.wz = min(self.wz + self.step_w, self.max_wz)
        elif key == "d":
            self.wz = max(self.wz - self.step_w, -self.max_wz)
        elif key == " ":
            self.vx = self.wz = 0.0
        elif key in ("q", "\x03"):
            return False
        self.vx, self.wz = round(self.vx, 3), round(self.wz, 3)
        return True


def build_parser() -> argparse.ArgumentParser:
    """The command line: no options of its own (ROS arguments pass to rclpy); --help prints the keys."""
    return argparse.ArgumentParser(prog="teleop", description=__doc__.split("\n", 1)[0], epilog=HELP,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)


def main(argv=None) -> int:
    from rclpy.utilities import remove_ros_args

    # --help (and a wrong option) is answered before the terminal is needed
    build_parser().parse_args(remove_ros_args(sys.argv if argv is None else ["teleop", *argv])[1:])

    import select
    import termios
    import time
    import tty

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float32MultiArray

    from multigait_control.core.status import RobotStatus
    from multigait_msgs_py import topics
    from multigait_msgs_py.codec import CodecError, gait_command_from_msg
    from multigait_msgs_py.rosutil import stamp_to_sec

    if not sys.stdin.isatty():
        print("teleop: needs an interactive terminal (stdin is not a TTY)", file=sys.stderr)
        return 2
    rclpy.init(args=argv)
    node = rclpy.create_node("teleop")
    pub = node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
    state = TeleopState()
    status = RobotStatus()

    def on_gait(m):
        try:
            c = gait_command_from_msg(m)
        except CodecError:
            return
        status.on_gait(c.active_gait, c.frequency)

    def on_diag(m):
        for st in m.status:
            status.on_diagnostic(st.name, st.message, {kv.key: kv.value for kv in st.values})

    node.create_subscription(Odometry, topics.ODOM, lambda m: status.on_odom(
        stamp_to_sec(m.header.stamp), m.twist.twist.linear.x, time.monotonic()), topics.sensor_qos())
    node.create_subscription(JointState, topics.JOINT_STATES, lambda m: status.on_joint_states(
        stamp_to_sec(m.header.stamp), m.velocity, m.effort), topics.sensor_qos())
    node.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, on_gait, topics.gait_qos())
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diag, 10)
    shown = 0.0
    # callbacks on their own thread: 200 Hz /joint_states and 50 Hz /odom would starve a
    # spin_once per key poll; publishing from this thread is safe in rclpy
    import threading

    threading.Thread(target=rclpy.spin, args=(node,), daemon=True).start()
    old = termios.tcgetattr(sys.stdin)
    print(HELP)
    try:
        tty.setcbreak(sys.stdin.fileno())
        running = True
        while running and rclpy.ok():
            if select.select([sys.stdin], [], [], 0.1)[0]:
                running = state.apply(sys.stdin.read(1))
            now = time.monotonic()
            if now - shown > 0.5:
                shown = now
                print(f"\r\033[Kcmd vx {state.vx:+.2f} m/s wz {state.wz:+.2f} rad/s || {status.line(now)}",
                      end="", flush=True)
            msg = Twist()
            msg.linear.x, msg.angular.z = state.vx, state.wz
            pub.publish(msg)
    except KeyboardInterrupt:
        pass
    finally:
        termios.tcsetattr(sys.stdin, termios.TCSADRAIN, old)
        pub.publish(Twist())
        node.destroy_node()
        rclpy.try_shutdown()
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
