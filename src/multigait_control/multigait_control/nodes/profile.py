"""Command profiles: ramps and steps of forward speed from YAML, played on /cmd_vel by sim time.

    python -m multigait_control.nodes.profile ramp            # config/profiles/ramp.yaml
    python -m multigait_control.nodes.profile my_profile.yaml

YAML: ``rate`` (Hz) and ``segments``, each ``hold: {speed, duration}`` or
``ramp: {from, to, duration}`` (m/s, s); optional ``yaw_rate`` (rad/s) per segment.
The player follows /clock, so a lock-step run plays the profile in sim time; it exits
after the last segment (the stack then sees a stale command and decays to standing).
"""

from __future__ import annotations

import argparse
import sys

import yaml

from multigait_control.core.profiles import VelocityProfile


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("profile", help="profile name (config/profiles) or YAML file")
    a, ros = ap.parse_known_args(argv)
    try:
        prof = VelocityProfile.load(a.profile)
    except (ValueError, FileNotFoundError, yaml.YAMLError) as exc:
        print(f"profile: {exc}", file=sys.stderr)
        return 2

    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.executors import ExternalShutdownException
    from rosgraph_msgs.msg import Clock

    from multigait_msgs_py import topics
    from multigait_msgs_py.rosutil import stamp_to_sec

    rclpy.init(args=ros)
    node = rclpy.create_node("command_profile")
    pub = node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
    state = {"t0": None, "next": 0.0, "done": False}

    def on_clock(msg):
        t = stamp_to_sec(msg.clock)
        if state["t0"] is None:
            state["t0"] = t
            node.get_logger().info(f"playing {a.profile} ({prof.duration:.1f} s of sim time)")
        rel = t - state["t0"]
        if rel + 1e-9 < state["next"]:
            return
        state["next"] = rel + 1.0 / prof.rate
        vx, wz = prof.command(rel)
        cmd = Twist()
        cmd.linear.x = vx
        cmd.angular.z = wz
        pub.publish(cmd)
        if rel >= prof.duration:
            state["done"] = True

    node.create_subscription(Clock, topics.CLOCK, on_clock, topics.clock_qos())
    try:
        while rclpy.ok() and not state["done"]:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
