"""Message definitions of the ROS 2 Jazzy interfaces, from rosbags' type store (pure Python).

One place for the bags (MCAP schemas, CDR decoding) and the Foxglove bridge (channel schemas).
"""

from __future__ import annotations

import struct

_TYPESTORE = None


class MessageTypeMissing(LookupError):
    """A message type name that is malformed or whose Python package is not installed."""


def message_class(msgtype: str):
    """The rclpy message class of a rosbag2 type name (``pkg/msg/Name``), e.g.
    ``sensor_msgs/msg/JointState``; MessageTypeMissing if the name is malformed or the
    package is not installed here (tf2_msgs before ``scripts/setup.sh`` built it, say)."""
    import importlib

    try:
        pkg, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise MessageTypeMissing(f"message type {msgtype!r} is not installed in this environment") from None


def typestore():
    """The ROS 2 Jazzy type store of rosbags (message definitions, hashes, CDR (de)serialisation)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def ros2msg(msgtype: str) -> str:
    """The ``ros2msg`` schema text of ``msgtype`` (e.g. ``tf2_msgs/msg/TFMessage``): its fields, then
    each nested type's after a ``MSG: pkg/msg/Name`` separator, as MCAP and Foxglove expect.

    Raises KeyError for a type that is not a Jazzy standard interface."""
    if msgtype not in typestore().fielddefs:
        raise KeyError(f"unknown message type {msgtype!r}")
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return text


def cdr_stamp_ns(data: bytes) -> int:
    """Sim-time stamp (ns) of a serialised message whose first field is a Header or a Time.

    CDR: a 4-byte encapsulation header (byte 1 is 1 for little endian), then int32 sec and
    uint32 nanosec, 4-aligned from the start of the payload, so at bytes 4..12.
    """
    fmt = "<iI" if data[1] == 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    return sec * 1_000_000_000 + nsec
