"""Command profiles: ramps and steps of forward speed from YAML, played by sim time.

    python -m multigait_control.nodes.profile ramp            # config/profiles/ramp.yaml
    python -m multigait_control.nodes.profile my_profile.yaml --start 0

YAML: ``rate`` (Hz) and ``segments``, each ``hold: {speed, duration}`` or
``ramp: {from, to, duration}`` (m/s, s); optional ``yaw_rate`` (rad/s) per segment.

The player follows /clock. It publishes the command of every 20 ms control tick on
/cmd_vel_stamped (TwistStamped, stamp = the tick), ``--lead`` s of sim time ahead of the
clock, so the policy and the selector take the command in force at their tick's stamp
and a lock-step run does not depend on when messages arrive; and it publishes /cmd_vel
at ``rate`` for other listeners. The profile starts at sim time ``--start`` (default: the
first control tick after the first /clock it hears). After the last segment it holds the
last command for 1 s, decays to standing at 1 m/s^2 (what a stale /cmd_vel does), sends
a final standing command that covers every later tick, and exits.
"""

from __future__ import annotations

import argparse
import math
import sys

import yaml

from multigait_control.core.profiles import StampedSchedule, VelocityProfile


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("profile", help="profile name (config/profiles) or YAML file")
    ap.add_argument("--start", type=float, default=None, help="sim time (s) the profile starts at")
    ap.add_argument("--lead", type=float, default=0.5, help="how far (s of sim time) stamped commands run ahead")
    ap.add_argument("--control-dt", type=float, default=0.02, help="control tick period (s)")
    ap.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                    help="send nothing until /cmd_vel_stamped has N subscriptions (lock-step: the policy and "
                         "the selector), so none of them misses the first commands")
    a, ros = ap.parse_known_args(argv)
    try:
        prof = VelocityProfile.load(a.profile)
    except (ValueError, FileNotFoundError, yaml.YAMLError) as exc:
        print(f"profile: {exc}", file=sys.stderr)
        return 2
    if a.start is not None and not (math.isfinite(a.start) and a.start >= 0):
        print(f"profile: --start must be a sim time >= 0, got {a.start}", file=sys.stderr)
        return 2

    import rclpy
    from geometry_msgs.msg import Twist, TwistStamped
    from rclpy.executors import ExternalShutdownException
    from rosgraph_msgs.msg import Clock

    from multigait_msgs_py import topics
    from multigait_msgs_py.rosutil import stamp_to_sec, to_stamp

    rclpy.init(args=ros)
    node = rclpy.create_node("command_profile")
    pub = node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
    pub_stamped = node.create_publisher(TwistStamped, topics.CMD_VEL_STAMPED, topics.command_qos(depth=1000))
    state = {"schedule": None, "next": 0.0}

    def on_clock(msg):
        if pub_stamped.get_subscription_count() < a.wait_subscribers:
            return  # the sim resends /clock in lock-step, so this comes back once they match
        t = stamp_to_sec(msg.clock)
        sched = state["schedule"]
        if sched is None:
            start = a.start if a.start is not None else math.ceil(t / a.control_dt - 1e-9) * a.control_dt
            sched = state["schedule"] = StampedSchedule(prof, start, a.control_dt)
            node.get_logger().info(f"playing {a.profile} from t={start:.2f} s ({prof.duration:.1f} s of sim time)")
        for stamp, vx, wz in sched.due(t, a.lead):
            m = TwistStamped()
            m.header.stamp = to_stamp(stamp)
            m.twist.linear.x, m.twist.angular.z = vx, wz
            pub_stamped.publish(m)
        if t + 1e-9 >= state["next"]:
            state["next"] = t + 1.0 / prof.rate
            vx, wz = sched.command(t)
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = vx, wz
            pub.publish(cmd)

    node.create_subscription(Clock, topics.CLOCK, on_clock, topics.clock_qos())
    try:
        while rclpy.ok() and not (state["schedule"] is not None and state["schedule"].done):
            rclpy.spin_once(node, timeout_sec=0.1)
        # let the last messages reach late-matching subscribers before the publisher goes away
        end = node.get_clock().now().nanoseconds + 500_000_000
        while rclpy.ok() and node.get_clock().now().nanoseconds < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
