"""Rebuilding a bag whose recorder could not close it (SIGKILL, power loss): ``record --reindex BAG``.

Like ``ros2 bag reindex``. The recorder commits an MCAP chunk at least every 0.5 s
(writer.McapFile.COMMIT_S), but a file it never closed has no summary or footer, and its
metadata.yaml still says zero messages, so rosbags and the mcap readers refuse it. Here
each storage file is read record by record up to its last complete chunk; the original
bag is kept as ``<BAG>.crashed`` (nothing recorded is thrown away) and a closed bag with
every message read takes its place.
"""

from __future__ import annotations

import os
from pathlib import Path

from multigait_control.bags.types import BagError
from multigait_control.bags.writer import BagSummary, BagWriter


def read_complete_messages(path: Path):
    """(topic, msgtype, log_time ns, data) of every message in the complete records of an
    MCAP file, in file order, stopping at the first truncated or corrupt record."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas, channels = {}, {}
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = (rec.topic, schemas.get(rec.schema_id, ""))
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    topic, msgtype = channels[rec.channel_id]
                    yield topic, msgtype, rec.log_time, bytes(rec.data)
        except (McapError, EOFError, ValueError, OSError):
            return  # the end of what was written completely


def _file_index(f: Path) -> tuple[int, str]:
    """<name>_<i>.mcap sorts by i (bag_10 after bag_2)."""
    stem = f.stem.rpartition("_")[2]
    return (int(stem), f.name) if stem.isdigit() else (-1, f.name)


def _custom_data(bag: Path) -> dict:
    """custom_data of the bag's metadata.yaml (the recorder writes it at open), {} if unreadable."""
    import yaml

    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return dict(info.get("custom_data") or {})
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return {}


def reindex(path: str | Path) -> BagSummary:
    """Rebuild the bag at ``path`` from its MCAP files' complete records (see the module
    docstring); BagError for a missing bag, an sqlite3 bag or an existing ``.crashed`` copy."""
    path = Path(path)
    files = sorted(path.glob("*.mcap")) if path.is_dir() else []
    if not files:
        if path.is_dir() and any(path.glob("*.db3")):
            raise BagError(f"{path}: sqlite3 bags commit every second and need no reindex; "
                           "their metadata.yaml is rewritten by `ros2 bag reindex`")
        raise BagError(f"{path}: no bag with MCAP files to reindex")
    crashed = path.with_name(path.name + ".crashed")
    if crashed.exists():
        raise BagError(f"{crashed} exists already: a bag is never overwritten")
    os.rename(path, crashed)
    writer = BagWriter(path, custom_data=_custom_data(crashed)).open()
    for f in sorted(crashed.glob("*.mcap"), key=_file_index):
        for topic, msgtype, t_ns, data in read_complete_messages(f):
            if not writer.has_topic(topic):
                writer.add_topic(topic, msgtype)
            writer.write(topic, t_ns, data)
    return writer.close()
