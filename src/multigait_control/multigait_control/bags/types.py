"""Bag basics shared by writer, reader, player and analysis: errors, the ROS 2 type store, CDR stamps, QoS."""

from __future__ import annotations

from multigait_msgs_py.schemas import cdr_stamp_ns, typestore  # noqa: F401 - the bag modules take them here

NS = 1_000_000_000
#: rosbag2 metadata format written: 8 is what ROS 2 Jazzy writes and reads (9 changed the QoS encoding).
BAG_VERSION = 8
#: custom_data key saying what the message timestamps are: "receive" (wall ns) or "sim" (sim-time ns).
STAMP_KEY = "multigait.timestamps"


class BagError(Exception):
    """A bag that cannot be written or read as asked; ``str()`` is a one-line message for the user."""


class BagWriteError(BagError):
    """Writing failed (disk full, file too large, I/O error); the bag was closed readable with what was saved."""


def check_msgtype(msgtype: str) -> None:
    """Raise BagError unless ``msgtype`` (e.g. ``sensor_msgs/msg/JointState``) is a known Jazzy type."""
    if msgtype not in typestore().fielddefs:
        raise BagError(f"unknown message type {msgtype!r} (not a ROS 2 Jazzy standard interface)")


def header_first(msgtype: str) -> bool:
    """True when the type's first field is a std_msgs/Header or a builtin_interfaces/Time (e.g. Clock)."""
    fields = typestore().fielddefs.get(msgtype, ((), []))[1]
    return bool(fields) and fields[0][1][-1] in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def make_qos(reliability: int, durability: int, history: int = 3, depth: int = 0, liveliness: int = 1,
             deadline_ns: int = 0, lifespan_ns: int = 0, lease_ns: int = 0, avoid_ros_conventions: bool = False):
    """rosbags ``Qos`` from the rmw enum values (reliable 1 / best effort 2, transient local 1 / volatile 2,
    keep last 1 / keep all 2 / unknown 3) and durations in ns, as rosbag2 stores offered profiles."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def t(ns: int) -> QosTime:
        return QosTime(int(ns) // NS, int(ns) % NS)

    return Qos(QosHistory(history), int(depth), QosReliability(reliability), QosDurability(durability),
               t(deadline_ns), t(lifespan_ns), QosLiveliness(liveliness), t(lease_ns), bool(avoid_ros_conventions))




def serialize(msg, msgtype: str) -> bytes:
    """CDR bytes of a rosbags message dataclass (for writing synthetic bags in tests and tools)."""
    return bytes(typestore().serialize_cdr(msg, msgtype))
