"""Writing rosbag2 directories (MCAP or sqlite3 storage), splitting by size or duration, salvage on a full disk.

Bags are rosbag2 directories in rosbag2's own on-disk format, written with the ``rosbags``
library so that ``ros2 bag info/play`` on a ROS 2 Jazzy machine reads them:
``<dir>/metadata.yaml`` (format version 8, Jazzy's) plus one or more storage files
``<dir>/<dir name>_<i>.mcap`` (message definitions embedded as ``ros2msg`` schemas) or
``.db3`` (sqlite3). Messages are stored as the raw CDR bytes received, each with a
timestamp in integer nanoseconds (receive wall time, or sim time; see ``BagWriter``).
Nothing here imports rclpy.
"""

from __future__ import annotations

import math
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

import numpy as np

from multigait_control.bags.types import BAG_VERSION, NS, BagError, BagWriteError, check_msgtype, typestore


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
            self._last_commit = time.monotonic()

        #: a chunk is committed at least this often (s of wall time), so a recorder that is
        #: killed loses at most this much (``reindex`` recovers the rest)
        COMMIT_S = 0.5

        def size(self) -> int:
            return self.bio.tell() + self.chunk.bio.tell()

        def write(self, connection, timestamp: int, data) -> None:
            super().write(connection, timestamp, data)
            if time.monotonic() - self._last_commit > self.COMMIT_S:
                self.close_chunk()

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
            self._last_commit = time.monotonic()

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
