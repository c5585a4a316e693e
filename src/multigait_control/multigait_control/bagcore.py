"""ROS-free core of the bag tools (record, replay, analyze): rosbag2 writing, reading and analysis.

Bags are rosbag2 directories in rosbag2's own on-disk format, written with the ``rosbags``
library so that ``ros2 bag info/play`` on a ROS 2 Jazzy machine reads them:
``<dir>/metadata.yaml`` (format version 8, Jazzy's) plus one or more storage files
``<dir>/<dir name>_<i>.mcap`` (message definitions embedded as ``ros2msg`` schemas) or
``.db3`` (sqlite3). Messages are stored as the raw CDR bytes received, each with a
timestamp in integer nanoseconds (receive wall time, or sim time; see ``BagWriter``).

Pieces:
    BagWriter       writing, splitting by size or duration, and salvage on a full disk;
    Bag             reading, with every failure turned into a one-line ``BagError``;
    Player / RedriveSchedule   the timing of ``replay`` (no ROS: publishing is a callback);
    load_run / analyze_run     the gait-transition analysis of ``analyze``.

Nothing here imports rclpy: the nodes in record.py, replay.py and analyze.py are shells.
"""

from __future__ import annotations

import json
import math
import struct
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from io import BytesIO
from pathlib import Path

import numpy as np

from multigait_control import metrics
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import CodecError, decode_gait_command
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.dynamics import JointDynamics

NS = 1_000_000_000
#: rosbag2 metadata format written: 8 is what ROS 2 Jazzy writes and reads (9 changed the QoS encoding).
BAG_VERSION = 8
#: custom_data key saying what the message timestamps are: "receive" (wall ns) or "sim" (sim-time ns).
STAMP_KEY = "multigait.timestamps"


class BagError(Exception):
    """A bag that cannot be written or read as asked; ``str()`` is a one-line message for the user."""


class BagWriteError(BagError):
    """Writing failed (disk full, file too large, I/O error); the bag was closed readable with what was saved."""


# ------------------------------------------------------------------ type store
_TYPESTORE = None


def typestore():
    """The ROS 2 Jazzy type store of rosbags (message definitions, hashes, CDR (de)serialisation)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def check_msgtype(msgtype: str) -> None:
    """Raise BagError unless ``msgtype`` (e.g. ``sensor_msgs/msg/JointState``) is a known Jazzy type."""
    if msgtype not in typestore().fielddefs:
        raise BagError(f"unknown message type {msgtype!r} (not a ROS 2 Jazzy standard interface)")


def header_first(msgtype: str) -> bool:
    """True when the type's first field is a std_msgs/Header or a builtin_interfaces/Time (e.g. Clock)."""
    fields = typestore().fielddefs.get(msgtype, ((), []))[1]
    return bool(fields) and fields[0][1][-1] in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def cdr_stamp_ns(data: bytes) -> int:
    """Sim-time stamp (ns) of a serialised message whose first field is a Header or a Time.

    CDR: a 4-byte encapsulation header (byte 1 is 1 for little endian), then int32 sec and
    uint32 nanosec, 4-aligned from the start of the payload, so at bytes 4..12.
    """
    fmt = "<iI" if data[1] == 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    return sec * NS + nsec


def make_qos(reliability: int, durability: int, history: int = 3, depth: int = 0, liveliness: int = 1,
             deadline_ns: int = 0, lifespan_ns: int = 0, lease_ns: int = 0, avoid_ros_conventions: bool = False):
    """rosbags ``Qos`` from the rmw enum values (reliable 1 / best effort 2, transient local 1 / volatile 2,
    keep last 1 / keep all 2 / unknown 3) and durations in ns, as rosbag2 stores offered profiles."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def t(ns: int) -> QosTime:
        return QosTime(int(ns) // NS, int(ns) % NS)

    return Qos(QosHistory(history), int(depth), QosReliability(reliability), QosDurability(durability),
               t(deadline_ns), t(lifespan_ns), QosLiveliness(liveliness), t(lease_ns), bool(avoid_ros_conventions))


# ------------------------------------------------------------------ storage files
def _mcap_file_class():
    from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk, write_record, write_string

    class McapFile(McapWriter):
        """One MCAP file of a bag: rosbags' MCAP writer with durable chunk commits and tail salvage.

        A chunk (about 1 MiB) counts as committed once it and its message indexes are
        written and flushed; ``salvage`` cuts the file back to the last committed chunk
        (dropping more chunks while the summary does not fit) and writes the summary, so a
        disk that filled up mid-chunk still leaves a valid MCAP file.
        """

        ext = "mcap"

        def __init__(self, path: Path):  # noqa: D107 - mirrors McapWriter.__init__ with an explicit file name
            from importlib.metadata import version

            self.path = path
            self.bio = path.open("xb")
            self.bio.write(b"\x89MCAP\x30\r\n")
            rec = BytesIO()
            write_string(rec, "ros2")
            write_string(rec, f"rosbags-{version('rosbags')}")
            write_record(self.bio, 0x01, rec)
            self.bio.flush()
            self.schemas, self.channels, self.chunks = [], [], []
            self._new_chunk = lambda: PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
            self.chunk = self._new_chunk()
            self.compression = ""
            self.compressor = lambda x: x
            self.message_start_time = 2**63 - 1
            self.message_end_time = 0
            self.channel_stats: dict[int, int] = {}
            self._header_end = self.bio.tell()
            #: committed chunks: (file offset where the chunk starts, end offset, {cid: n}, t_min, t_max)
            self._commits: list[tuple[int, int, dict[int, int], int, int]] = []

        def size(self) -> int:
            return self.bio.tell() + self.chunk.bio.tell()

        def close_chunk(self) -> None:
            start, n = self.bio.tell(), len(self.chunks)
            counts = {cid: len(m) for cid, m in self.chunk.msgs.items()}
            t0, t1 = self.chunk.message_start_time, self.chunk.message_end_time
            try:
                super().close_chunk()
                self.bio.flush()  # why: only bytes that reached the file may count as committed
            except BaseException:
                del self.chunks[n:]
                raise
            self._commits.append((start, self.bio.tell(), counts, t0, t1))

        def salvage(self, version: int, metadata: Callable[[], str]) -> int:
            """Close the file readable after a failed write; return how many written messages were lost."""
            lost = sum(len(m) for m in self.chunk.msgs.values())
            self.chunk = self._new_chunk()
            while True:
                good = self._commits[-1][1] if self._commits else self._header_end
                try:
                    self.bio.close()
                except OSError:
                    pass  # the failed buffer cannot be flushed; the file is cut back below anyway
                self.bio = self.path.open("r+b")
                self.bio.truncate(good)
                self.bio.seek(good)
                del self.chunks[len(self._commits):]
                self.channel_stats = {cid: 0 for cid in self.channel_stats}
                for _, _, counts, _, _ in self._commits:
                    for cid, k in counts.items():
                        self.channel_stats[cid] += k
                self.message_start_time = min((c[3] for c in self._commits), default=2**63 - 1)
                self.message_end_time = max((c[4] for c in self._commits), default=0)
                try:
                    self.close(version, metadata())
                    return lost
                except OSError:
                    if not self._commits:
                        raise
                    lost += sum(self._commits.pop()[2].values())  # make room for the summary

        def counts(self) -> dict[int, int]:
            return dict(self.channel_stats)

        def time_range(self) -> tuple[int, int]:
            return self.message_start_time, self.message_end_time

    return McapFile


def _sqlite_file_class():
    import sqlite3

    from rosbags.rosbag2.enums import CompressionMode
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

    class Sqlite3File(Sqlite3Writer):
        """One sqlite3 file of a bag, committed every second or MiB so that a failure loses little."""

        ext = "db3"
        COMMIT_S = 1.0
        COMMIT_BYTES = 2**20

        def __init__(self, path: Path):  # noqa: D107 - Sqlite3Writer names the file after the directory
            self.path = path
            self.conn = sqlite3.connect(f"file:{path}", uri=True)
            self.conn.executescript(self.SQLITE_SCHEMA.replace("'rosbags'", "'jazzy'"))
            self.cursor = self.conn.cursor()
            self._compression = CompressionMode.NONE
            self._committed: dict[int, int] = defaultdict(int)
            self._pending: dict[int, int] = defaultdict(int)
            self._trange = [2**63 - 1, 0]
            self._ptrange = [2**63 - 1, 0]
            self._pending_bytes = 0
            self._last_commit = time.monotonic()

        def size(self) -> int:
            return self.path.stat().st_size + self._pending_bytes

        def write(self, connection, timestamp: int, data) -> None:
            try:
                super().write(connection, timestamp, data)
            except sqlite3.Error as exc:
                raise OSError(f"sqlite3: {exc}") from None
            self._pending[connection.id] += 1
            self._ptrange = [min(self._ptrange[0], timestamp), max(self._ptrange[1], timestamp)]
            self._pending_bytes += len(data) + 16
            if self._pending_bytes > self.COMMIT_BYTES or time.monotonic() - self._last_commit > self.COMMIT_S:
                self._commit()

        def _commit(self) -> None:
            try:
                self.conn.commit()
            except sqlite3.Error as exc:
                raise OSError(f"sqlite3: {exc}") from None
            for cid, k in self._pending.items():
                self._committed[cid] += k
            self._trange = [min(self._trange[0], self._ptrange[0]), max(self._trange[1], self._ptrange[1])]
            self._pending.clear()
            self._pending_bytes = 0
            self._last_commit = time.monotonic()

        def add_connection(self, connection, offered_qos_profiles: str) -> None:
            super().add_connection(connection, offered_qos_profiles)
            self._committed[connection.id] += 0

        def close(self, version: int, metadata: str) -> None:
            try:
                self._commit()
                super().close(version, metadata)
            except sqlite3.Error as exc:
                raise OSError(f"sqlite3: {exc}") from None

        def salvage(self, version: int, metadata: Callable[[], str]) -> int:
            lost = sum(self._pending.values())
            try:
                self.conn.rollback()  # why: the uncommitted transaction may be partial; the last commit is whole
            except sqlite3.Error:
                pass
            self._pending.clear()
            try:
                super().close(version, metadata())
            except sqlite3.Error:
                self.conn.close()  # committed rows stay readable; only the in-file metadata row is missing
            return lost

        def counts(self) -> dict[int, int]:
            return dict(self._committed)

        def time_range(self) -> tuple[int, int]:
            return self._trange[0], self._trange[1]

    return Sqlite3File


@dataclass
class _FileInfo:
    path: str
    start_ns: int
    duration_ns: int
    message_count: int


@dataclass
class BagSummary:
    """What a closed bag holds: per-topic message counts, start and duration (ns), files, lost messages."""

    path: str
    counts: dict[str, int]
    start_ns: int
    duration_ns: int
    files: list[str]
    lost: int = 0

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())


class BagWriter:
    """Writes one rosbag2 bag directory, split into several storage files when asked.

    Args:
        path: the bag directory; it must not exist yet (rosbag2 never overwrites a bag).
        storage: "mcap" (default) or "sqlite3".
        max_bytes: start a new file once the current one reaches this size (0: no split by size).
        max_duration_s: start a new file once a message is this much later than the file's first (0: none).
        custom_data: string pairs stored in metadata.yaml (``STAMP_KEY`` says what timestamps mean).

    ``add_topic`` registers a topic with its offered QoS profiles (rosbag2 stores them with the
    topic; ``ros2 bag play`` offers them again). ``write`` takes the raw CDR bytes and a timestamp
    in ns. metadata.yaml is rewritten after every split and at ``close``, so the files already
    finished stay described even if the process is killed. On an OSError while writing, the
    writer salvages the bag (see the storage classes), writes metadata.yaml with the counts that
    are really in the files, and raises ``BagWriteError``; the writer is closed afterwards.
    """

    def __init__(self, path: str | Path, storage: str = "mcap", max_bytes: int = 0, max_duration_s: float = 0.0,
                 custom_data: dict[str, str] | None = None):
        self.path = Path(path)
        if storage not in ("mcap", "sqlite3"):
            raise BagError(f"storage must be mcap or sqlite3, got {storage!r}")
        if self.path.exists():
            raise BagError(f"{self.path} exists already; rosbag2 never overwrites a bag, choose a new -o")
        if max_bytes < 0 or max_duration_s < 0:
            raise BagError("--max-bag-size and --max-bag-duration must be >= 0")
        self.storage_id = storage
        self.max_bytes = int(max_bytes)
        self.max_duration_ns = int(round(max_duration_s * NS))
        self.custom_data = dict(custom_data or {})
        self._file_cls = _mcap_file_class() if storage == "mcap" else _sqlite_file_class()
        self._conns: dict[str, object] = {}
        self._qos_yaml: dict[str, str] = {}
        self._files: list[_FileInfo] = []
        self._file_counts: list[dict[str, int]] = []
        self._file = None
        self._file_start_ns: int | None = None
        self._closed = False
        self._lost = 0
        self._lock = threading.Lock()

    # -------------------------------------------------------------- public
    def open(self) -> BagWriter:
        try:
            self.path.mkdir(parents=True)
        except FileExistsError:
            raise BagError(f"{self.path} exists already; rosbag2 never overwrites a bag") from None
        except OSError as exc:
            raise BagError(f"cannot create the bag directory {self.path}: {exc}") from None
        self._open_file()
        self._write_metadata()
        return self

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, *exc) -> None:
        if not self._closed:
            self.close()

    def has_topic(self, topic: str) -> bool:
        return topic in self._conns

    @property
    def topics(self) -> list[str]:
        return list(self._conns)

    def add_topic(self, topic: str, msgtype: str, offered_qos: Iterable = ()) -> None:
        """Register ``topic`` of ``msgtype`` (rosbag2 name, e.g. ``nav_msgs/msg/Odometry``)."""
        from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinition, MessageDefinitionFormat
        from rosbags.rosbag2.metadata import dump_qos_v8

        check_msgtype(msgtype)
        with self._lock:
            if topic in self._conns:
                raise BagError(f"topic {topic} is registered twice")
            ts = typestore()
            msgdef, _ = ts.generate_msgdef(msgtype, ros_version=2)
            qos = list(offered_qos)
            conn = Connection(
                id=len(self._conns) + 1, topic=topic, msgtype=msgtype,
                msgdef=MessageDefinition(MessageDefinitionFormat.MSG, msgdef), digest=ts.hash_rihs01(msgtype),
                msgcount=0, ext=ConnectionExtRosbag2(serialization_format="cdr", offered_qos_profiles=qos), owner=self,
            )
            self._conns[topic] = conn
            self._qos_yaml[topic] = dump_qos_v8(qos)
            if self._file is not None:
                self._register(conn)

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """Append one message (raw CDR ``data``) of a registered ``topic`` at ``t_ns`` nanoseconds."""
        with self._lock:
            if self._closed:
                raise BagWriteError(f"bag {self.path} is closed")
            conn = self._conns.get(topic)
            if conn is None:
                raise BagError(f"topic {topic} was not registered with add_topic")
            try:
                if self._file_start_ns is not None and (
                    (self.max_bytes and self._file.size() >= self.max_bytes)
                    or (self.max_duration_ns and t_ns - self._file_start_ns >= self.max_duration_ns)
                ):
                    self._roll()
                self._file.write(conn, int(t_ns), data)
                if self._file_start_ns is None:
                    self._file_start_ns = int(t_ns)
            except OSError as exc:
                self._fail(exc)

    def close(self) -> BagSummary:
        """Finish the current file and write metadata.yaml; idempotent."""
        with self._lock:
            if not self._closed:
                try:
                    self._finish_file()
                except OSError as exc:
                    self._fail(exc)
                self._closed = True
                self._write_metadata()
            return self.summary()

    def summary(self) -> BagSummary:
        counts = {t: 0 for t in self._conns}
        for fc in self._file_counts:
            for t, k in fc.items():
                counts[t] += k
        start, end = self._span()
        return BagSummary(str(self.path), counts, start, max(0, end - start), [f.path for f in self._files],
                          self._lost)

    # ------------------------------------------------------------- internals
    def _open_file(self) -> None:
        name = f"{self.path.name}_{len(self._files)}.{self._file_cls.ext}"
        self._file = self._file_cls(self.path / name)
        self._file_types: set[str] = set()
        self._file_start_ns = None
        for conn in self._conns.values():
            self._register(conn)

    def _register(self, conn) -> None:
        """Add ``conn`` to the current file (each file carries every schema and channel it needs)."""
        try:
            if conn.msgtype not in self._file_types:
                self._file.add_msgtype(conn)
                self._file_types.add(conn.msgtype)
            self._file.add_connection(conn, self._qos_yaml[conn.topic])
        except OSError as exc:
            self._fail(exc)

    def _file_metadata(self) -> str:
        """The rosbag2 metadata text that rosbag2's MCAP plugin stores inside each file."""
        return _yaml_dump(self._metadata_dict()["rosbag2_bagfile_information"])

    def _finish_file(self) -> None:
        """Close the current storage file and record what it holds."""
        f, self._file = self._file, None
        if f is None:
            return
        f.close(BAG_VERSION, self._file_metadata())
        self._record_file(f)

    def _record_file(self, f) -> None:
        by_id = {c.id: t for t, c in self._conns.items()}
        counts = {by_id[cid]: k for cid, k in f.counts().items() if cid in by_id}
        t0, t1 = f.time_range()
        n = sum(counts.values())
        self._files.append(_FileInfo(f.path.name, t0 if n else 0, max(0, t1 - t0) if n else 0, n))
        self._file_counts.append(counts)

    def _roll(self) -> None:
        self._finish_file()
        self._write_metadata()
        self._open_file()

    def _fail(self, exc: OSError) -> None:
        """Salvage after a failed write: cut the file back to what is whole, describe it, and raise."""
        f, self._file = self._file, None
        self._closed = True
        detail = ""
        if f is not None:
            try:
                self._lost += f.salvage(BAG_VERSION, self._file_metadata)
                self._record_file(f)
            except OSError as exc2:
                detail = f"; could not close {f.path.name} ({exc2}), it is left out of the bag"
                try:
                    f.path.unlink()
                except OSError:
                    pass
        try:
            self._write_metadata()
        except OSError as exc3:
            detail += f"; metadata.yaml could not be written ({exc3})"
        s = self.summary()
        raise BagWriteError(
            f"writing {self.path} failed: {exc.strerror or exc}; closed the bag readable with "
            f"{s.message_count} messages ({s.lost} received but not saved){detail}"
        ) from None

    def _span(self) -> tuple[int, int]:
        infos = [f for f in self._files if f.message_count]
        if not infos:
            return 0, 0
        return min(f.start_ns for f in infos), max(f.start_ns + f.duration_ns for f in infos)

    def _metadata_dict(self) -> dict:
        counts = self.summary().counts
        start, end = self._span()
        files = list(self._files)
        if self._file is not None:
            # why: rosbag2 lists the file being written too; its counts arrive when it is finished
            files.append(_FileInfo(self._file.path.name, 0, 0, 0))
        return {"rosbag2_bagfile_information": {
            "version": BAG_VERSION,
            "storage_identifier": self.storage_id,
            "relative_file_paths": [f.path for f in files],
            "duration": {"nanoseconds": max(0, end - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(counts.values()),
            "topics_with_message_count": [
                {"topic_metadata": {"name": t, "type": c.msgtype, "serialization_format": "cdr",
                                    "offered_qos_profiles": self._qos_yaml[t], "type_description_hash": c.digest},
                 "message_count": counts.get(t, 0)}
                for t, c in self._conns.items()
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [{"path": f.path, "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                       "duration": {"nanoseconds": f.duration_ns}, "message_count": f.message_count}
                      for f in files],
            "custom_data": self.custom_data or None,
            "ros_distro": "jazzy",
        }}

    def _write_metadata(self) -> None:
        d = self._metadata_dict()
        if self._closed:
            # a closed bag lists only finished files; drop an in-progress entry left by a failure
            info = d["rosbag2_bagfile_information"]
            info["relative_file_paths"] = [f.path for f in self._files]
        text = _yaml_dump(d)
        target = self.path / "metadata.yaml"
        tmp = target.with_suffix(".yaml.tmp")
        try:
            tmp.write_text(text, "utf8")
            tmp.replace(target)  # why: atomic, a reader never sees half a metadata file
        except OSError:
            tmp.unlink(missing_ok=True)
            target.write_text(text, "utf8")  # a full disk may still take an overwrite in place


def _yaml_dump(obj) -> str:
    from ruamel.yaml import YAML

    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    s = BytesIO()
    yaml.dump(obj, s)
    return s.getvalue().decode()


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


# ------------------------------------------------------------------ replay timing
@dataclass
class PlayOptions:
    """``rate`` (playback speed factor), ``start_offset_s`` (skip this much of the bag's start),
    ``loop`` (repeat until stopped), ``topics`` (None: all)."""

    rate: float = 1.0
    start_offset_s: float = 0.0
    loop: bool = False
    topics: list[str] | None = None


def precise_sleep_until(deadline: float, stop: threading.Event | None = None) -> bool:
    """Sleep until ``time.perf_counter() >= deadline``; False if ``stop`` was set first.

    The OS sleep overshoots by up to a scheduler tick, so the last 2 ms are spun.
    """
    while True:
        left = deadline - time.perf_counter()
        if stop is not None and stop.is_set():
            return False
        if left <= 0:
            return True
        if left > 0.002:
            time.sleep(min(left - 0.0015, 0.05))
        elif left > 0.0002:
            time.sleep(0)


class Player:
    """Republishes a bag's messages with their recorded timing, like ``ros2 bag play``.

    ``publish(topic, data)`` is called for each message at wall time
    ``t_start + (t_msg - t_first) / rate`` where ``t_first`` is the bag start plus
    ``start_offset_s``. Messages are preloaded into memory (bag reading would add jitter of
    a chunk's parse time, ~ms, to the schedule) in one pass per loop.
    """

    def __init__(self, bag: Bag, options: PlayOptions, publish: Callable[[str, bytes], None]):
        if not options.rate > 0:
            raise BagError(f"--rate must be > 0, got {options.rate}")
        if options.start_offset_s < 0:
            raise BagError(f"--start-offset must be >= 0, got {options.start_offset_s}")
        if options.topics is not None:
            unknown = [t for t in options.topics if t not in bag.topics]
            if unknown:
                raise BagError(f"bag {bag.path} has no {', '.join(unknown)} (it has {', '.join(sorted(bag.topics))})")
        self.bag, self.options, self.publish = bag, options, publish
        self.published = 0
        self.loops = 0

    def load(self) -> list[tuple[str, int, bytes]]:
        start = self.bag.start_ns + int(round(self.options.start_offset_s * NS))
        return [(t, ts, d) for t, _, ts, d in self.bag.messages(self.options.topics, start_ns=start)]

    def run(self, stop: threading.Event) -> int:
        """Play (and loop) until done or ``stop`` is set; return the number of messages published."""
        msgs = self.load()
        if not msgs:
            return 0
        # with no offset the first message is the origin (robust to a start time missing from metadata)
        base = self.bag.start_ns + int(round(self.options.start_offset_s * NS)) if self.options.start_offset_s \
            else msgs[0][1]
        while not stop.is_set():
            t0 = time.perf_counter()
            for topic, ts, data in msgs:
                if not precise_sleep_until(t0 + (ts - base) / NS / self.options.rate, stop):
                    return self.published
                self.publish(topic, data)
                self.published += 1
            self.loops += 1
            if not self.options.loop:
                break
            base = msgs[0][1]  # later loops start right away with the first message
        return self.published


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


class RedriveSchedule:
    """Re-drive: the bag's /cmd_vel (and optionally /gait_command) on the bag's sim-time axis.

    ``pop_due(elapsed_s)`` returns the messages whose offset from the start (bag sim time of
    the bag's first reference sample plus ``start_offset_s``), divided by ``rate``, is at most
    ``elapsed_s`` of the live stack's sim time (or wall time when it has no /clock). The
    newest message of each topic before the start offset is due at once, so the command in
    force at the offset applies from the beginning.
    """

    def __init__(self, bag: Bag, with_gait_command: bool = False, rate: float = 1.0, start_offset_s: float = 0.0):
        if not rate > 0:
            raise BagError(f"--rate must be > 0, got {rate}")
        want = [topics.CMD_VEL] + ([topics.GAIT_COMMAND] if with_gait_command else [])
        present = [t for t in want if t in bag.topics]
        if topics.CMD_VEL not in present:
            raise BagError(f"bag {bag.path} has no {topics.CMD_VEL} to re-drive")
        if with_gait_command and topics.GAIT_COMMAND not in present:
            raise BagError(f"bag {bag.path} has no {topics.GAIT_COMMAND} (drop --with-gait-command)")
        msgs = [(t, ts, d) for t, _, ts, d in bag.messages(present)]
        ref = None if bag.custom_data.get(STAMP_KEY) == "sim" else sim_time_reference(bag)
        ts = np.array([m[1] for m in msgs], np.int64)
        if bag.custom_data.get(STAMP_KEY) == "sim":
            sim, origin = ts / NS, bag.start_ns / NS
            self.time_base = "sim"
        elif ref is not None:
            sim, origin = map_to_sim(ts, ref), float(np.min(ref[1]))
            self.time_base = "sim"
        else:
            sim, origin = ts / NS, bag.start_ns / NS
            self.time_base = "receive"
        origin += start_offset_s
        late = [(float((s - origin) / rate), t, d) for s, (t, _, d) in zip(sim, msgs) if s >= origin]
        early: dict[str, bytes] = {}
        for s, (t, _, d) in zip(sim, msgs):
            if s < origin:
                early[t] = d
        self.queue = [(0.0, t, d) for t, d in early.items()] + late
        self.queue.sort(key=lambda x: x[0])
        self.types = {t: bag.topics[t].msgtype for t in present}
        self._i = 0

    #: pop_due takes the live sim time elapsed since the live stack's first /clock
    absolute = False

    def pop_due(self, elapsed_s: float) -> list[tuple[str, bytes]]:
        out = []
        while self._i < len(self.queue) and self.queue[self._i][0] <= elapsed_s + 1e-9:
            out.append(self.queue[self._i][1:])
            self._i += 1
        return out

    @property
    def done(self) -> bool:
        return self._i >= len(self.queue)

    @property
    def next_due(self) -> float | None:
        return self.queue[self._i][0] if not self.done else None


class ExactRedriveSchedule(RedriveSchedule):
    """Exact re-drive of a lock-step run recorded from t = 0 into a fresh lock-step stack.

    The bag's /cmd_vel_applied (the command each recorded policy tick used, stamped with
    the tick) goes out on /cmd_vel_stamped ``lead_s`` of sim time ahead of the tick, and
    each /gait_command when the live clock reaches the selector slot it was received in
    (the policy node stamps a gait command on receipt, rounded to that slot grid). With
    the same sim seed and no live selector, the live joint states equal the recorded ones.
    ``pop_due`` takes the live absolute sim time (s).
    """

    absolute = True

    def __init__(self, bag: Bag, selector_period: float = 0.2, lead_s: float = 0.5):
        need = [topics.CMD_VEL_APPLIED, topics.GAIT_COMMAND]
        missing = [t for t in need if t not in bag.topics or not bag.topics[t].count]
        if missing:
            raise BagError(f"bag {bag.path} has no {' or '.join(missing)}: an exact re-drive needs what the "
                           "policy applied (record every topic of the stack)")
        applied = [(cdr_stamp_ns(d) / NS, d) for _, _, _, d in bag.messages([topics.CMD_VEL_APPLIED])]
        first = min(t for t, _ in applied)
        if first > 1e-6:
            raise BagError(f"bag {bag.path} starts at t={first:.3f} s: an exact re-drive needs the run from "
                           "t=0 (record it with the sim's lockstep_wait_subscribers)")
        gait = [(ts, d) for _, _, ts, d in bag.messages([topics.GAIT_COMMAND])]
        gts = np.array([g[0] for g in gait], np.int64)
        if bag.custom_data.get(STAMP_KEY) == "sim":
            gsim = gts / NS
        else:
            ref = sim_time_reference(bag)
            if ref is None:
                raise BagError(f"bag {bag.path} has neither {topics.CLOCK} nor {topics.JOINT_STATES} "
                               f"to place {topics.GAIT_COMMAND} in sim time")
            gsim = map_to_sim(gts, ref)
        slots = np.round(gsim / selector_period) * selector_period
        self.queue = [(max(t - lead_s, 0.0), topics.CMD_VEL_STAMPED, d) for t, d in applied]
        self.queue += [(float(s), topics.GAIT_COMMAND, d) for s, (_, d) in zip(slots, gait)]
        self.queue.sort(key=lambda x: x[0])
        self.types = {topics.CMD_VEL_STAMPED: bag.topics[topics.CMD_VEL_APPLIED].msgtype,
                      topics.GAIT_COMMAND: bag.topics[topics.GAIT_COMMAND].msgtype}
        self.time_base = "sim"
        self.end_s = max(t for t, _ in applied)
        self._i = 0


# ------------------------------------------------------------------ recorder statistics
class LagStats:
    """Histogram of the recorder's lag (s): callback time minus middleware receive time, 0.1 ms bins to 10 s."""

    BIN = 1e-4

    def __init__(self):
        self.hist = np.zeros(100_001, np.int64)
        self.n = 0
        self.max = 0.0

    def add(self, lag_s: float) -> None:
        lag_s = max(0.0, lag_s)
        self.hist[min(int(lag_s / self.BIN), len(self.hist) - 1)] += 1
        self.n += 1
        self.max = max(self.max, lag_s)

    def percentile(self, p: float) -> float:
        if not self.n:
            return 0.0
        k = int(np.searchsorted(np.cumsum(self.hist), math.ceil(p / 100.0 * self.n)))
        return (k + 1) * self.BIN

    def as_dict(self) -> dict:
        return {"n": self.n, "p50_ms": self.percentile(50) * 1e3, "p99_ms": self.percentile(99) * 1e3,
                "max_ms": self.max * 1e3}


# ------------------------------------------------------------------ analysis
@dataclass
class RunData:
    """The streams of a run, on the sim-time axis (s).

    Attributes:
        js_t (N,), q, qd, tau (N, 12): /joint_states header stamps, positions (rad),
            velocities (rad/s), applied torques (N m), joints in robot.JOINT_NAMES order.
        odom_t (M,), v_body (M, 3): /odom header stamps and body-frame linear velocity (m/s).
        cmd_t (K,), cmd (K, 3): /cmd_vel arrival sim times and (linear.x, linear.y, angular.z).
        gait_t (G,), weights (G, 3), freq (G,): /gait_command arrival sim times, weights
            (walk, trot, gallop) and mean frequency (Hz).
        time_base: how headerless messages got their sim time ("clock", "joint_states" or "sim").
    """

    js_t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    odom_t: np.ndarray
    v_body: np.ndarray
    cmd_t: np.ndarray
    cmd: np.ndarray
    gait_t: np.ndarray
    weights: np.ndarray
    freq: np.ndarray
    time_base: str = "clock"
    notes: list[str] = field(default_factory=list)


REQUIRED = {topics.JOINT_STATES: topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.ODOM: topics.TOPIC_TYPES[topics.ODOM],
            topics.GAIT_COMMAND: topics.TOPIC_TYPES[topics.GAIT_COMMAND]}


def _monotone(t: np.ndarray) -> np.ndarray:
    """Mask keeping strictly increasing stamps (drops lock-step re-sends and a reset's rewind)."""
    if t.size == 0:
        return np.zeros(0, bool)
    prev = np.concatenate([[-np.inf], np.maximum.accumulate(t)[:-1]])
    return t > prev


def load_run(bag: Bag) -> RunData:
    """Read /joint_states, /odom, /gait_command and (if present) /cmd_vel of a bag into a RunData."""
    bag.require(REQUIRED)
    if topics.CMD_VEL in bag.topics:
        bag.require({topics.CMD_VEL: topics.TOPIC_TYPES[topics.CMD_VEL]})
    notes = []
    js_t, q, qd, tau = [], [], [], []
    names = list(robot.JOINT_NAMES)
    order = None
    for _, mt, _, data in bag.messages([topics.JOINT_STATES]):
        m = bag.decode(data, mt)
        if order is None:
            if sorted(m.name) != sorted(names):
                raise BagError(f"bag {bag.path}: /joint_states names {list(m.name)} are not the A1's 12 joints")
            order = [list(m.name).index(n) for n in names]
        if len(m.velocity) != 12 or len(m.effort) != 12 or len(m.position) != 12:
            continue
        js_t.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
        q.append(m.position[order])
        qd.append(m.velocity[order])
        tau.append(m.effort[order])
    js_t = np.asarray(js_t, float)
    keep = _monotone(js_t)
    if js_t.size and not keep.all():
        notes.append(f"dropped {int((~keep).sum())} /joint_states with repeated or earlier stamps")
    js = [np.asarray(a, float).reshape(-1, 12)[keep] for a in (q, qd, tau)] if js_t.size else [np.zeros((0, 12))] * 3
    js_t = js_t[keep]

    od_t, vb = [], []
    for _, mt, _, data in bag.messages([topics.ODOM]):
        m = bag.decode(data, mt)
        od_t.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
        lin = m.twist.twist.linear
        vb.append((lin.x, lin.y, lin.z))
    od_t = np.asarray(od_t, float)
    okeep = _monotone(od_t)
    vb = np.asarray(vb, float).reshape(-1, 3)[okeep]
    od_t = od_t[okeep]
    if js_t.size < 2 or od_t.size < 2:
        raise BagError(f"bag {bag.path}: too few /joint_states ({js_t.size}) or /odom ({od_t.size}) messages")

    if bag.custom_data.get(STAMP_KEY) == "sim":
        def to_sim(ts):
            return np.asarray(ts, np.int64) / NS
        time_base = "sim"
    else:
        ref = sim_time_reference(bag)
        time_base = "clock" if topics.CLOCK in bag.topics and bag.topics[topics.CLOCK].count else "joint_states"

        def to_sim(ts):
            return map_to_sim(np.asarray(ts, np.int64), ref)

    g_ts, w, f = [], [], []
    bad = 0
    for _, mt, ts, data in bag.messages([topics.GAIT_COMMAND]):
        m = bag.decode(data, mt)
        try:
            cmd = decode_gait_command([d.label for d in m.layout.dim], [int(d.size) for d in m.layout.dim], m.data)
        except CodecError:
            bad += 1
            continue
        g_ts.append(ts)
        w.append(cmd.weights)
        f.append(cmd.frequency)
    if bad:
        notes.append(f"skipped {bad} malformed /gait_command messages")
    if not g_ts:
        raise BagError(f"bag {bag.path}: no valid /gait_command message")
    c_ts, c = [], []
    if topics.CMD_VEL in bag.topics:
        for _, mt, ts, data in bag.messages([topics.CMD_VEL]):
            m = bag.decode(data, mt)
            c_ts.append(ts)
            c.append((m.linear.x, m.linear.y, m.angular.z))
    else:
        notes.append("no /cmd_vel in the bag: no tracking RMSE")
    return RunData(js_t, js[0], js[1], js[2], od_t, vb,
                   to_sim(c_ts) if c_ts else np.zeros(0), np.asarray(c, float).reshape(-1, 3),
                   to_sim(g_ts), np.asarray(w, float).reshape(-1, 3), np.asarray(f, float), time_base, notes)


@dataclass
class Transition:
    """A change of the gait command at sim time ``t`` (s): ``kind`` "gait" (argmax of the weights
    changed) or "frequency" (same gait, mean frequency changed)."""

    t: float
    kind: str
    from_gait: str
    to_gait: str
    from_freq: float
    to_freq: float


def find_transitions(run: RunData, freq_tol: float = 1e-3) -> list[Transition]:
    out = []
    active = np.argmax(run.weights, axis=1)
    for i in range(1, len(run.gait_t)):
        a0, a1 = int(active[i - 1]), int(active[i])
        f0, f1 = float(run.freq[i - 1]), float(run.freq[i])
        if a0 != a1 or abs(f1 - f0) > freq_tol:
            out.append(Transition(float(run.gait_t[i]), "gait" if a0 != a1 else "frequency",
                                  GAIT_NAMES[a0], GAIT_NAMES[a1], f0, f1))
    return out


def velocity_ratio(js_t: np.ndarray, qd: np.ndarray, t: float, window: float = 1.0) -> dict | None:
    """Section 4.2.4 safety ratio around a switch at ``t`` (s).

    ratio = max |q_dot| over [t, t + window) / max |q_dot| over [t + window, t + 2 window),
    over all 12 joints, plus the same per joint type (hip, thigh, calf) and per joint.
    None if /joint_states does not cover both windows (one sample period of slack).
    """
    dt = float(np.median(np.diff(js_t))) if js_t.size > 1 else 0.0
    if js_t.size < 2 or js_t[0] > t + dt * 1.5 or js_t[-1] < t + 2 * window - dt * 1.5:
        return None
    a = (js_t >= t) & (js_t < t + window)
    b = (js_t >= t + window) & (js_t < t + 2 * window)
    if not a.any() or not b.any():
        return None
    ma = np.abs(qd[a]).max(axis=0)
    mb = np.abs(qd[b]).max(axis=0)

    def r(x, y):
        return float(x / y) if y > 0 else None

    types = {jt: [i for i, n in enumerate(robot.JOINT_NAMES) if f"_{jt}_" in n] for jt in robot.JOINTS_PER_LEG}
    return {
        "ratio": r(ma.max(), mb.max()),
        "max_first_s": float(ma.max()), "max_next_s": float(mb.max()),
        "by_type": {jt: r(ma[ix].max(), mb[ix].max()) for jt, ix in types.items()},
        "by_joint": {n: r(ma[i], mb[i]) for i, n in enumerate(robot.JOINT_NAMES)},
    }


def segment_metrics(run: RunData, t0: float, t1: float, joint: JointDynamics = JointDynamics()) -> dict:
    """CoT and tracking error over the sim-time segment [t0, t1).

    cot: mean over /joint_states samples of sum_j |q_dot_j tau_j| / (m g max(|v|, 0.1 m/s)), with
        m = robot.NOMINAL_MASS, |v| the planar body speed hypot(v_x, v_y) from /odom interpolated
        to the sample times (the floor keeps standing still finite, see the paper-reading notes).
    cot_energy: mean power / (m g max(mean |v|, 0.1 m/s)), the energy-per-distance form.
    Both use multigait_control.metrics, the definitions every evaluation shares.
    power: metrics.power_breakdown of the segment (positive and negative work, per joint, and
        what passive damping and friction loss take, for ``joint``: a bag does not carry the
        sim's joint dynamics, so the default is the sim's default, the paper's model).
    rmse_vx: RMS of /odom twist.linear.x minus the /cmd_vel linear.x in force, at /odom samples
        after the first /cmd_vel (None without /cmd_vel).
    """
    sel = (run.js_t >= t0) & (run.js_t < t1)
    out = {"t0": float(t0), "t1": float(t1), "duration": float(t1 - t0), "n_joint_states": int(sel.sum()),
           "cot": None, "cot_energy": None, "mean_power_w": None, "mean_speed": None, "rmse_vx": None,
           "mean_cmd_vx": None, "power": None}
    speed_od = np.hypot(run.v_body[:, 0], run.v_body[:, 1])
    if sel.sum() >= 2:
        power = metrics.joint_power(run.qd[sel], run.tau[sel])
        speed = np.interp(run.js_t[sel], run.odom_t, speed_od)
        out["cot"] = float(np.mean(metrics.cost_of_transport(power, robot.NOMINAL_MASS, speed)))
        out["mean_power_w"] = float(power.mean())
        out["mean_speed"] = float(speed.mean())
        out["cot_energy"] = metrics.mean_cot(power, robot.NOMINAL_MASS, speed)
        out["power"] = metrics.power_breakdown(run.qd[sel], run.tau[sel], robot.NOMINAL_MASS, speed, joint.damping,
                                               joint.frictionloss, joint_names=robot.JOINT_NAMES)
    if run.cmd_t.size:
        osel = (run.odom_t >= t0) & (run.odom_t < t1) & (run.odom_t >= run.cmd_t[0])
        if osel.any():
            idx = np.searchsorted(run.cmd_t, run.odom_t[osel], side="right") - 1
            cmd_vx = run.cmd[idx, 0]
            out["rmse_vx"] = metrics.tracking_rmse(run.v_body[osel, 0], cmd_vx)
            out["mean_cmd_vx"] = float(cmd_vx.mean())
    return out


def analyze_run(run: RunData, window: float = 1.0) -> dict:
    """The analysis report (JSON-ready): transitions with their ratios, segments with CoT and RMSE."""
    trans = find_transitions(run)
    items = []
    for i, tr in enumerate(trans):
        vr = velocity_ratio(run.js_t, run.qd, tr.t, window)
        nxt = trans[i + 1].t if i + 1 < len(trans) else math.inf
        items.append({**asdict(tr), **(vr or {"ratio": None}),
                      "complete": vr is not None, "overlaps_next": bool(nxt < tr.t + 2 * window)})
    t_start, t_end = float(run.js_t[0]), float(run.js_t[-1]) + 1e-9
    bounds = [t_start] + [tr.t for tr in trans if t_start < tr.t < t_end] + [t_end]
    active = np.argmax(run.weights, axis=1)
    segments = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        k = np.searchsorted(run.gait_t, a + 1e-9, side="right") - 1
        seg = segment_metrics(run, a, b)
        seg["gait"] = GAIT_NAMES[int(active[k])] if k >= 0 else None
        seg["frequency"] = float(run.freq[k]) if k >= 0 else None
        segments.append(seg)
    clean = [x["ratio"] for x in items if x["complete"] and not x["overlaps_next"] and x["ratio"] is not None]
    return {
        "time_base": run.time_base,
        "sim_time": {"start": t_start, "end": float(run.js_t[-1])},
        "messages": {"joint_states": int(run.js_t.size), "odom": int(run.odom_t.size),
                     "gait_command": int(run.gait_t.size), "cmd_vel": int(run.cmd_t.size)},
        "gait_changes": sum(1 for x in trans if x.kind == "gait"),
        "frequency_changes": sum(1 for x in trans if x.kind == "frequency"),
        "ratio_window_s": window,
        "ratio_summary": {"n": len(clean), "mean": float(np.mean(clean)) if clean else None,
                          "median": float(np.median(clean)) if clean else None,
                          "max": float(np.max(clean)) if clean else None},
        "transitions": items,
        "segments": segments,
        "notes": list(run.notes),
    }


def write_report(report: dict, run: RunData, out_dir: Path, json_name: str = "analysis.json",
                 max_plots: int = 20, plots: bool = True) -> list[Path]:
    """Write the JSON report and (``plots``) the PNG plots into ``out_dir``; return the files written.

    transition_<i>.png: joint velocities (rad/s) from 1 s before to 2 s after switch i, the
    two ratio windows shaded (a Fig. 9b/c-style plot); ratios.png: the ratio histogram (Fig. 9a);
    segments.png: CoT and tracking RMSE per segment.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [out_dir / json_name]
    written[0].write_text(json.dumps(report, indent=2))
    if not plots:
        return written
    import matplotlib

    matplotlib.use("Agg")  # why: headless; never needs a display
    import matplotlib.pyplot as plt

    colors = {"hip": "tab:blue", "thigh": "tab:orange", "calf": "tab:green"}
    w = report["ratio_window_s"]
    for i, tr in enumerate(report["transitions"][:max_plots]):
        t = tr["t"]
        sel = (run.js_t >= t - w) & (run.js_t <= t + 2 * w)
        fig, ax = plt.subplots(figsize=(8, 4))
        for j, name in enumerate(robot.JOINT_NAMES):
            jt = name.split("_")[1]
            ax.plot(run.js_t[sel] - t, run.qd[sel, j], color=colors[jt], lw=0.8,
                    label=jt if name.startswith("FR_") else None)
        ax.axvline(0.0, color="k", ls="--", lw=1)
        ax.axvspan(0, w, color="red", alpha=0.08)
        ax.axvspan(w, 2 * w, color="gray", alpha=0.08)
        ratio = "n/a" if tr["ratio"] is None else f"{tr['ratio']:.2f}"
        ax.set_title(f"{tr['from_gait']} {tr['from_freq']:.2f} Hz -> {tr['to_gait']} {tr['to_freq']:.2f} Hz "
                     f"at t={t:.2f} s, ratio {ratio}")
        ax.set_xlabel("time from switch (s)")
        ax.set_ylabel("joint velocity (rad/s)")
        ax.legend(loc="upper right")
        p = out_dir / f"transition_{i:03d}.png"
        fig.tight_layout()
        fig.savefig(p, dpi=90)
        plt.close(fig)
        written.append(p)
    ratios = [x["ratio"] for x in report["transitions"] if x["ratio"] is not None]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    if ratios:
        ax.hist(ratios, bins=min(30, max(5, len(ratios))))
    ax.set_xlabel("max joint velocity ratio (first s / next s)")
    ax.set_ylabel("switches")
    fig.tight_layout()
    fig.savefig(out_dir / "ratios.png", dpi=90)
    plt.close(fig)
    written.append(out_dir / "ratios.png")
    segs = report["segments"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    mids = [(s["t0"] + s["t1"]) / 2 for s in segs]
    widths = [s["duration"] * 0.9 for s in segs]
    a1.bar(mids, [s["cot"] or 0.0 for s in segs], width=widths)
    a1.set_ylabel("CoT")
    a2.bar(mids, [s["rmse_vx"] or 0.0 for s in segs], width=widths, color="tab:orange")
    a2.set_ylabel("RMSE v_x (m/s)")
    a2.set_xlabel("sim time (s)")
    fig.tight_layout()
    fig.savefig(out_dir / "segments.png", dpi=90)
    plt.close(fig)
    written.append(out_dir / "segments.png")
    return written


def serialize(msg, msgtype: str) -> bytes:
    """CDR bytes of a rosbags message dataclass (for writing synthetic bags in tests and tools)."""
    return bytes(typestore().serialize_cdr(msg, msgtype))
