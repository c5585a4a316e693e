"""Reading rosbag2 directories, with every failure turned into a one-line ``BagError``."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from multigait_control.bags.types import NS, BagError, cdr_stamp_ns, typestore
from multigait_msgs_py import topics


# ------------------------------------------------------------------ reading
@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: rosbag2 type name, message count, offered QoS (rosbags ``Qos`` list)."""

    name: str
    msgtype: str
    count: int
    qos: tuple


class Bag:
    """A rosbag2 bag opened for reading (directory with metadata.yaml, or a bare .mcap/.db3 file).

    Every failure (missing path, unreadable or invalid metadata, missing, truncated or corrupt
    storage file, undecodable message) raises ``BagError`` with a one-line message.
    """

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import Reader

        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f"no bag at {self.path}")
        if self.path.is_dir() and not (self.path / "metadata.yaml").exists():
            raise BagError(f"{self.path} is not a rosbag2 bag (no metadata.yaml)")
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as exc:  # noqa: BLE001 - any parser failure on a bad file becomes a clean message
            raise BagError(f"cannot read bag {self.path}: {_oneline(exc)}") from None
        self._register_bag_types()
        self.topics: dict[str, TopicInfo] = {}
        for c in self._reader.connections:
            prev = self.topics.get(c.topic)
            self.topics[c.topic] = TopicInfo(c.topic, c.msgtype, c.msgcount + (prev.count if prev else 0),
                                             tuple(c.ext.offered_qos_profiles))

    def _register_bag_types(self) -> None:
        """Add the definitions a bag carries for types the Jazzy store lacks (so they decode too)."""
        from rosbags.typesys import get_types_from_msg

        ts = typestore()
        for c in self._reader.connections:
            if c.msgtype not in ts.fielddefs and c.msgdef.data:
                try:
                    ts.register(get_types_from_msg(c.msgdef.data, c.msgtype))
                except Exception:  # noqa: BLE001 - an unusable definition shows up when the type is needed
                    pass

    @property
    def start_ns(self) -> int:
        return self._reader.start_time if self._reader.message_count else 0

    @property
    def end_ns(self) -> int:
        return self._reader.end_time if self._reader.message_count else 0

    @property
    def message_count(self) -> int:
        return self._reader.message_count

    @property
    def custom_data(self) -> dict[str, str]:
        return dict(self._reader.storage.metadata.custom or {}) if hasattr(self._reader, "storage") else {}

    def close(self) -> None:
        self._reader.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def require(self, needed: dict[str, str]) -> None:
        """Raise BagError unless every topic in ``needed`` ({topic: type}) is in the bag with that type."""
        missing = [t for t in needed if t not in self.topics]
        if missing:
            raise BagError(f"bag {self.path} lacks {', '.join(missing)} (it has {', '.join(sorted(self.topics))})")
        for t, msgtype in needed.items():
            if self.topics[t].msgtype != msgtype:
                raise BagError(f"bag {self.path}: {t} has type {self.topics[t].msgtype}, expected {msgtype}")

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None
                 ) -> Iterator[tuple[str, str, int, bytes]]:
        """(topic, type, timestamp ns, raw CDR) in timestamp order; ``topics`` None: all of them.

        A full read (no ``start_ns``) checks the number of messages of each topic against the
        metadata: a damaged chunk that the storage reader skips is an error, not a shorter run.
        """
        want = None if topics is None else set(topics)
        conns = [c for c in self._reader.connections if want is None or c.topic in want]
        if not conns:
            return
        seen: dict[str, int] = defaultdict(int)
        try:
            for conn, t, data in self._reader.messages(connections=conns, start=start_ns):
                seen[conn.topic] += 1
                yield conn.topic, conn.msgtype, t, data
        except BagError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise BagError(f"cannot read bag {self.path}: {_oneline(exc)}") from None
        if start_ns is None:
            for topic in {c.topic for c in conns}:
                if seen[topic] != self.topics[topic].count:
                    raise BagError(f"bag {self.path} is damaged: metadata lists {self.topics[topic].count} "
                                   f"{topic} messages, the storage holds {seen[topic]}")

    def decode(self, data: bytes, msgtype: str):
        """Deserialise raw CDR into rosbags' message dataclass; BagError on an unknown type or bad bytes."""
        try:
            return typestore().deserialize_cdr(data, msgtype)
        except KeyError:
            raise BagError(f"bag {self.path}: unknown message type {msgtype!r}") from None
        except Exception as exc:  # noqa: BLE001
            raise BagError(f"bag {self.path}: corrupt {msgtype} message: {_oneline(exc)}") from None


def _oneline(exc: BaseException) -> str:
    text = str(exc).strip().replace("\n", " ") or type(exc).__name__
    return text if len(text) < 300 else text[:297] + "..."


def sim_time_reference(bag: Bag) -> tuple[np.ndarray, np.ndarray] | None:
    """(bag timestamps ns, sim time s) pairs to map a headerless message to the sim time it arrived in.

    From /clock when the bag has it, else from the /joint_states header stamps; None if neither.
    """
    for topic in (topics.CLOCK, topics.JOINT_STATES):
        if topic in bag.topics and bag.topics[topic].count:
            ts, sim = [], []
            for _, _, t, data in bag.messages([topic]):
                ts.append(t)
                sim.append(cdr_stamp_ns(data) / NS)
            return np.asarray(ts, np.int64), np.asarray(sim, float)
    return None


def map_to_sim(bag_ts: np.ndarray, ref: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Sim time (s) in force at each bag timestamp: the latest reference sample at or before it."""
    ref_ts, ref_sim = ref
    order = np.argsort(ref_ts, kind="stable")
    ref_ts, ref_sim = ref_ts[order], np.maximum.accumulate(ref_sim[order])
    idx = np.searchsorted(ref_ts, np.asarray(bag_ts, np.int64), side="right") - 1
    return ref_sim[np.clip(idx, 0, len(ref_sim) - 1)]
