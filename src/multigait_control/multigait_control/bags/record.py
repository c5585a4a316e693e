"""The ``record`` executable: records the stack's topics into a rosbag2 bag (like ``ros2 bag record``).

    python -m multigait_control.bags.record -o run1                      # every topic of topics.TOPIC_TYPES, MCAP
    python -m multigait_control.bags.record -o run1 --topics /joint_states /odom --storage sqlite3
    python -m multigait_control.bags.record -o run1 --max-bag-size 100000000 --max-bag-duration 60
    python -m multigait_control.bags.record --benchmark [benchmark options]   # see bags/bag_benchmark.py

Contract:
    * Serialized (``raw=True``) subscriptions: the CDR bytes received are written as they are,
      so nothing is decoded, re-encoded or lost in between.
    * QoS: reliability and durability of the stack's publishers (topics.sensor_qos, command_qos,
      clock_qos, gait_qos; /gait_command is transient-local so its latched command is recorded
      too), with a deep keep-last history (``--depth``, default 1000) so that a burst waits in
      the reader's queue instead of overwriting older samples there. A stall of the recorder
      itself is covered by the writers' history: the sim keeps topics.PUBLISHER_DEPTH samples
      of each stream (2 s of /joint_states at 500 Hz) for a reader that has not acked them.
    * Timestamps (ns): the middleware receive time (wall clock) of each message, or with
      ``--use-sim-time-stamps`` its header stamp (messages without a header: the latest /clock
      or header stamp seen); metadata.yaml says which (custom_data ``multigait.timestamps``).
    * A topic's connection is added to the bag at its first message, with the QoS profiles its
      publishers offer (from discovery), as rosbag2 does; topics that never published are added
      at the end with the stack's nominal profile, so metadata.yaml lists every recorded topic.
    * SIGINT and SIGTERM stop the recording: messages already received are drained, the bag is
      closed and readable. Exit status 0; 2 for bad arguments (unknown topic or type, existing
      output); 1 if writing failed (disk full): the bag is then closed readable with what was
      saved and the error is logged.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time

from multigait_control.bags.ros import message_class, subscription_qos, to_bag_qos
from multigait_control.bags.types import (
    STAMP_KEY,
    BagError,
    BagWriteError,
    cdr_stamp_ns,
    check_msgtype,
    header_first,
)
from multigait_control.bags.writer import BagWriter, LagStats
from multigait_msgs_py import topics


def parse_topics(requested: list[str] | None) -> dict[str, str]:
    """{topic: type} from ``--topics`` (``/name`` of a stack topic, or ``/name:pkg/msg/Type``)."""
    if not requested:
        return dict(topics.TOPIC_TYPES)
    out = {}
    for item in requested:
        name, _, msgtype = item.partition(":")
        if not name.startswith("/"):
            name = "/" + name
        msgtype = msgtype or topics.TOPIC_TYPES.get(name, "")
        if not msgtype:
            raise BagError(f"unknown topic {name}: not a stack topic ({', '.join(topics.TOPIC_TYPES)}); "
                           f"give its type as {name}:pkg/msg/Type")
        check_msgtype(msgtype)
        message_class(msgtype)
        out[name] = msgtype
    return out


class Recorder:
    """The recorder node's shell: raw subscriptions feeding a BagWriter.

    ``on_message`` runs in the executor thread; the writer has its own lock, so ``close``
    from the main thread is safe.
    """

    def __init__(self, node, writer: BagWriter, topic_types: dict[str, str], depth: int = 1000,
                 use_sim_stamps: bool = False):
        self.node = node
        self.writer = writer
        self.types = topic_types
        self.use_sim = use_sim_stamps
        self.counts = dict.fromkeys(topic_types, 0)
        self.lag = LagStats()
        self.failure: BagWriteError | None = None
        self.last_sim_ns = 0
        self._header = {t: header_first(mt) for t, mt in topic_types.items()}
        self._qos = {}
        self._subs = {}
        self._matched: dict[str, int] = {}
        for topic, msgtype in topic_types.items():
            qos = subscription_qos(topic, depth)
            self._qos[topic] = qos
            self._subs[topic] = node.create_subscription(message_class(msgtype), topic, self._callback(topic), qos,
                                                         raw=True)

    #: at most this many queued messages are taken per executor callback (fairness between topics)
    DRAIN = 500

    def _callback(self, topic: str):
        def cb(data: bytes, info: dict) -> None:
            self.on_message(topic, data, info)
            # why: the executor takes one message per wait (about a millisecond of Python per message
            # on this machine, too slow for 1 kHz /joint_states); take the rest of the queue directly
            sub = self._subs[topic]
            for _ in range(self.DRAIN):
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, True)
                if got is None:
                    break
                self.on_message(topic, got[0], got[1])

        return cb

    def report_matches(self) -> None:
        """Log each change in a topic's matched publishers (seen from the subscription's side, so a
        logged match means its samples are accepted from then on)."""
        for topic, sub in self._subs.items():
            n = sub.get_publisher_count()
            if n != self._matched.get(topic, 0):
                self._matched[topic] = n
                self.node.get_logger().info(f"{topic}: {n} publisher(s)")

    def offered_qos(self, topic: str) -> list:
        """The publishers' offered profiles from discovery; the nominal profile when none is known."""
        try:
            infos = self.node.get_publishers_info_by_topic(topic)
        except Exception:  # noqa: BLE001 - discovery data is a nicety; fall back to the nominal profile
            infos = []
        profiles = [to_bag_qos(i.qos_profile) for i in infos if i.node_name != self.node.get_name()]
        return profiles or [to_bag_qos(self._qos[topic])]

    def on_message(self, topic: str, data: bytes, info: dict) -> None:
        if self.failure is not None:
            return
        now = time.time_ns()
        recv = info.get("received_timestamp") or now
        self.lag.add((now - recv) * 1e-9)
        if self._header[topic] and len(data) >= 12:
            stamp = cdr_stamp_ns(data)
            self.last_sim_ns = max(self.last_sim_ns, stamp)
        else:
            stamp = self.last_sim_ns
        try:
            if not self.writer.has_topic(topic):
                self.writer.add_topic(topic, self.types[topic], self.offered_qos(topic))
            self.writer.write(topic, stamp if self.use_sim else recv, data)
            self.counts[topic] += 1
        except BagWriteError as exc:
            self.failure = exc

    def finish(self):
        """Register the topics that never published, close the bag; return its summary."""
        for topic, msgtype in self.types.items():
            if not self.writer.has_topic(topic) and self.failure is None:
                try:
                    self.writer.add_topic(topic, msgtype, self.offered_qos(topic))
                except BagWriteError as exc:
                    self.failure = exc
        return self.writer.close()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="record", description="Record the multigait topics into a rosbag2 bag.")
    p.add_argument("-o", "--output", help="bag directory to create (must not exist)")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--topics", nargs="+", metavar="TOPIC",
                   help="topics to record (default: all stack topics); /name or /name:pkg/msg/Type")
    p.add_argument("--max-bag-size", type=int, default=0, metavar="BYTES", help="split files at this size (0: off)")
    p.add_argument("--max-bag-duration", type=float, default=0.0, metavar="S",
                   help="split files after this many seconds of messages (0: off)")
    p.add_argument("--use-sim-time-stamps", action="store_true",
                   help="stamp messages with their header stamp (sim time) instead of the receive time")
    p.add_argument("--depth", type=int, default=1000, help="subscription history depth (default 1000)")
    p.add_argument("--duration", type=float, default=0.0, metavar="S", help="stop after S wall seconds (0: never)")
    p.add_argument("--stats", metavar="FILE", help="write counts and lag statistics as JSON at exit")
    p.add_argument("--benchmark", action="store_true", help="run bags/bag_benchmark.py instead")
    p.add_argument("--reindex", metavar="BAG", help="rebuild a bag whose recorder was killed (the original is "
                                                    "kept as BAG.crashed) and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    from rclpy.utilities import remove_ros_args

    argv = remove_ros_args(sys.argv if argv is None else ["record", *argv])[1:]
    if "--benchmark" in argv:
        from multigait_control.bags import bag_benchmark

        return bag_benchmark.main([a for a in argv if a != "--benchmark"])
    args = build_parser().parse_args(argv)
    if args.reindex:
        from multigait_control.bags.reindex import reindex

        try:
            summary = reindex(args.reindex)
        except BagError as exc:
            print(f"record: error: {exc}", file=sys.stderr)
            return 2
        print(f"record: reindexed {args.reindex}: {summary.message_count} messages "
              f"(the original is {args.reindex}.crashed)")
        return 0
    if not args.output:
        print("record: error: -o/--output is required", file=sys.stderr)
        return 2
    try:
        if args.depth < 1:
            raise BagError("--depth must be >= 1")
        topic_types = parse_topics(args.topics)
        writer = BagWriter(args.output, args.storage, args.max_bag_size, args.max_bag_duration,
                           {STAMP_KEY: "sim" if args.use_sim_time_stamps else "receive"})
        writer.open()
    except BagError as exc:
        print(f"record: error: {exc}", file=sys.stderr)
        return 2
    return _run(args, writer, topic_types)


def _run(args, writer: BagWriter, topic_types: dict[str, str]) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()

    def on_signal(signum, frame):  # noqa: ARG001
        stop.set()

    # why: rclpy's own handler would shut the context down mid-write; we stop, drain and close instead
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a file-size limit then shows as an OSError, handled below
    node = rclpy.create_node("recorder")
    log = node.get_logger()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    rec = Recorder(node, writer, topic_types, args.depth, args.use_sim_time_stamps)
    node.create_timer(0.25, rec.report_matches)
    log.info(f"recording {len(topic_types)} topics to {writer.path} ({args.storage})")
    t_end = time.monotonic() + args.duration if args.duration > 0 else None
    try:
        while not stop.is_set() and rec.failure is None:
            executor.spin_once(timeout_sec=0.1)
            if t_end is not None and time.monotonic() >= t_end:
                break
        # drain: take what the middleware already holds before closing
        quiet = time.monotonic()
        while rec.failure is None and time.monotonic() - quiet < 0.2:
            before = sum(rec.counts.values())
            executor.spin_once(timeout_sec=0.02)
            if sum(rec.counts.values()) != before:
                quiet = time.monotonic()
    finally:
        summary = rec.finish()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    if args.stats:
        with open(args.stats, "w") as fh:
            json.dump({"received": rec.counts, "saved": summary.counts, "lost": summary.lost,
                       "lag": rec.lag.as_dict(), "files": summary.files, "duration_ns": summary.duration_ns}, fh)
    if rec.failure is not None:
        print(f"record: error: {rec.failure}", file=sys.stderr)
        return 1
    lag = rec.lag.as_dict()
    print(f"record: wrote {summary.message_count} messages on {sum(1 for v in summary.counts.values() if v)} topics "
          f"to {summary.path} in {len(summary.files)} file(s), {summary.duration_ns / 1e9:.2f} s; "
          f"lag p99 {lag['p99_ms']:.2f} ms", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
