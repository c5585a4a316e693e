"""ROS-side helpers shared by the bag CLIs (record, replay, benchmark): QoS and message classes."""

from __future__ import annotations

import importlib

from multigait_control.bags.types import BagError, make_qos
from multigait_msgs_py import topics


def subscription_qos(topic: str, depth: int):
    """The QoS the recorder subscribes ``topic`` with: its publishers' policies, history ``depth``."""
    from rclpy.qos import QoSProfile

    nominal = {
        topics.JOINT_STATES: topics.sensor_qos, topics.IMU: topics.sensor_qos, topics.ODOM: topics.sensor_qos,
        topics.FOOT_CONTACTS: topics.sensor_qos, topics.HEIGHT_MAP: topics.sensor_qos,
        topics.GAIT_PHASE: topics.sensor_qos, topics.CMD_VEL: topics.command_qos,
        topics.JOINT_COMMAND: topics.command_qos, topics.CMD_VEL_APPLIED: topics.command_qos,
        topics.CMD_VEL_STAMPED: topics.command_qos, topics.GAIT_COMMAND: topics.gait_qos,
        topics.CLOCK: topics.clock_qos,
    }.get(topic)
    base = nominal() if nominal is not None else QoSProfile(depth=10)  # /diagnostics and others: rclpy's default
    return QoSProfile(depth=depth, reliability=base.reliability, durability=base.durability,
                      history=base.history)


def to_bag_qos(profile):
    """rclpy QoSProfile -> rosbags Qos (as rosbag2 stores offered profiles in metadata.yaml)."""
    return make_qos(int(profile.reliability), int(profile.durability), int(profile.history), int(profile.depth),
                    int(profile.liveliness), profile.deadline.nanoseconds, profile.lifespan.nanoseconds,
                    profile.liveliness_lease_duration.nanoseconds, profile.avoid_ros_namespace_conventions)


def message_class(msgtype: str):
    """The Python class of a rosbag2 type name (``pkg/msg/Name``); BagError if it is not installed."""
    try:
        pkg, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise BagError(f"message type {msgtype!r} is not installed in this environment") from None
