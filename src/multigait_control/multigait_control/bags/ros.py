"""ROS-side helpers shared by the bag CLIs (record, replay, benchmark): QoS and message classes."""

from __future__ import annotations

from multigait_control.bags.types import BagError, make_qos
from multigait_msgs_py import schemas, topics


def subscription_qos(topic: str, depth: int):
    """The QoS the recorder subscribes ``topic`` with: its publishers' policies, history ``depth``."""
    return topics.nominal_qos(topic, depth)


def to_bag_qos(profile):
    """rclpy QoSProfile -> rosbags Qos (as rosbag2 stores offered profiles in metadata.yaml)."""
    return make_qos(int(profile.reliability), int(profile.durability), int(profile.history), int(profile.depth),
                    int(profile.liveliness), profile.deadline.nanoseconds, profile.lifespan.nanoseconds,
                    profile.liveliness_lease_duration.nanoseconds, profile.avoid_ros_namespace_conventions)


def message_class(msgtype: str):
    """The Python class of a rosbag2 type name (``pkg/msg/Name``); BagError if it is not installed."""
    try:
        return schemas.message_class(msgtype)
    except schemas.MessageTypeMissing as exc:
        raise BagError(str(exc)) from None
