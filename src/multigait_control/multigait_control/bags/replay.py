"""The ``replay`` executable: republishes a bag with its recorded timing (like ``ros2 bag play``).

    python -m multigait_control.bags.replay BAG [--rate R] [--start-offset S] [--loop] [--topics T ...]
    python -m multigait_control.bags.replay BAG --redrive [--with-gait-command] [--rate R] [--start-offset S]
    python -m multigait_control.bags.replay BAG --redrive --exact

Play mode publishes every selected topic (the bag's /clock included, as recorded) at wall
time ``(t_msg - t_start) / rate`` after the start, with the QoS reliability and durability
its publishers offered when it was recorded (so /gait_command stays transient-local).

Re-drive mode (``--redrive``) publishes only /cmd_vel (and /gait_command with
``--with-gait-command``) into a live stack, on the live stack's sim time: the bag's
messages are placed on the bag's sim-time axis (from its /clock, else its /joint_states
stamps) and each is sent when the live /clock has advanced as far from the start. Without a
live /clock within ``--clock-timeout`` seconds it paces by wall time instead (said on the log).

Exact re-drive (``--redrive --exact``) reproduces a lock-step run recorded from t = 0 with
every topic: start the sim in lock-step with the recorded seed and the policy node with
``lockstep:=true stamped_commands:=true``, but no selector (``bringup --mode lockstep
--selector none --exact-redrive``; without stamped_commands a first tick may run before the
re-driven stream arrives, on a zero command); the bag's
/cmd_vel_applied goes out on /cmd_vel_stamped ahead of the live clock and /gait_command
at the selector slot it arrived in (see bags.player.ExactRedriveSchedule). The live joint
states then equal the recorded ones, sample for sample.

Exit status: 0 when done or stopped by SIGINT/SIGTERM; 2 for a bad bag (truncated, corrupt,
missing topics, a message type not installed) or bad arguments, with one line on stderr.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time

from multigait_control.bags.player import ExactRedriveSchedule, Player, PlayOptions, RedriveSchedule
from multigait_control.bags.reader import Bag
from multigait_control.bags.ros import message_class, subscription_qos
from multigait_control.bags.types import BagError
from multigait_msgs_py import topics


def publisher_qos(bag: Bag, topic: str, depth: int = 1000):
    """Reliability and durability the bag's publishers offered for ``topic`` (stack defaults if unknown)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    offered = bag.topics[topic].qos if topic in bag.topics else ()
    base = subscription_qos(topic, depth)
    if not offered:
        return base
    rel = {q.reliability.value for q in offered}
    dur = {q.durability.value for q in offered}
    # rosbag2's rule: offer the weakest common policy so that every original subscriber still matches
    reliability = ReliabilityPolicy.BEST_EFFORT if 2 in rel else ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy.TRANSIENT_LOCAL if dur == {1} else DurabilityPolicy.VOLATILE
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=reliability, durability=durability)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="replay", description="Replay a rosbag2 bag of the multigait stack.")
    p.add_argument("bag", help="bag directory (or .mcap/.db3 file)")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    p.add_argument("--start-offset", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    p.add_argument("--loop", action="store_true", help="play again and again until stopped")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="replay only these topics")
    p.add_argument("--redrive", action="store_true", help="publish only /cmd_vel into a live stack, on its sim time")
    p.add_argument("--with-gait-command", action="store_true", help="re-drive /gait_command as well")
    p.add_argument("--exact", action="store_true",
                   help="re-drive: reproduce a lock-step run exactly (/cmd_vel_applied and /gait_command)")
    p.add_argument("--clock-timeout", type=float, default=5.0, metavar="S",
                   help="re-drive: wait this long for a live /clock before pacing by wall time (--exact: "
                        "for the live policy's subscriptions too, then fail)")
    p.add_argument("--wait-subscribers", type=float, default=2.0, metavar="S",
                   help="wait up to S seconds for a subscriber on each topic before starting (default 2)")
    p.add_argument("--delay", type=float, default=1.0, metavar="S",
                   help="after the subscribers matched, wait S seconds more before the first message")
    return p


def main(argv: list[str] | None = None) -> int:
    from rclpy.utilities import remove_ros_args

    args = build_parser().parse_args(remove_ros_args(sys.argv if argv is None else ["replay", *argv])[1:])
    try:
        bag = Bag(args.bag)
        if args.exact and not args.redrive:
            raise BagError("--exact needs --redrive")
        if args.exact and (args.rate != 1.0 or args.start_offset != 0.0):
            raise BagError("--exact reproduces the whole run at its own pace: drop --rate and --start-offset")
        if args.redrive:
            sched = (ExactRedriveSchedule(bag) if args.exact
                     else RedriveSchedule(bag, args.with_gait_command, args.rate, args.start_offset))
            types = dict(sched.types)
            player = None
        else:
            if args.with_gait_command:
                raise BagError("--with-gait-command needs --redrive")
            player = Player(bag, PlayOptions(args.rate, args.start_offset, args.loop, args.topics), None)
            types = {t: bag.topics[t].msgtype for t in (args.topics or sorted(bag.topics)) if t in bag.topics}
        classes = {}
        for t, msgtype in types.items():
            try:
                classes[t] = message_class(msgtype)
            except BagError as exc:
                raise BagError(f"cannot replay {t}: {exc} (leave it out with --topics)") from None
    except BagError as exc:
        print(f"replay: error: {exc}", file=sys.stderr)
        return 2
    return _run(args, bag, classes, player, sched if args.redrive else None)


def _run(args, bag: Bag, classes: dict, player: Player | None, sched: RedriveSchedule | None) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    node = rclpy.create_node("replay")
    log = node.get_logger()
    pubs = {t: node.create_publisher(cls, t, publisher_qos(bag, t)) for t, cls in classes.items()}

    def publish(topic: str, data: bytes) -> None:
        pubs[topic].publish(data)

    code = 0
    try:
        exact = sched is not None and sched.absolute
        # An exact re-drive's live policy waits for the stream from t = 0, so nothing may go out
        # before it listens: wait for it as long as for the live clock, and fail if it never does.
        waited = max(args.wait_subscribers, args.clock_timeout) if exact else args.wait_subscribers
        t_wait = time.monotonic() + waited
        while not stop.is_set() and time.monotonic() < t_wait and any(p.get_subscription_count() == 0
                                                                       for p in pubs.values()):
            time.sleep(0.02)  # why: the first messages of a volatile topic are lost until its subscribers match
        unheard = sorted(t for t, p in pubs.items() if p.get_subscription_count() == 0)
        if exact and unheard and not stop.is_set():
            raise BagError(f"no subscriber on {', '.join(unheard)} after {waited:g} s: an exact re-drive needs "
                           "the live lock-step stack's policy node (bringup --mode lockstep --selector none "
                           "--exact-redrive)")
        if len(unheard) < len(pubs):
            time.sleep(args.delay)  # the publisher sees a match before the subscriber accepts its samples
        if player is not None:
            player.publish = publish
            log.info(f"playing {bag.path}: {len(pubs)} topics at rate {args.rate}")
            n = player.run(stop)
            log.info(f"published {n} messages ({player.loops} loop(s))")
        else:
            n = _redrive(node, sched, publish, stop, args.clock_timeout, log)
            log.info(f"re-drove {n} messages")
        time.sleep(0.2)  # let the middleware hand the last samples over before the publishers go
    except BagError as exc:
        print(f"replay: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        bag.close()
    return code


def _redrive(node, sched: RedriveSchedule, publish, stop: threading.Event, clock_timeout: float, log) -> int:
    """Publish the schedule against the live /clock (or wall time); return the number published."""
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    live = {"t": None, "t0": None}

    def on_clock(msg) -> None:
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        if live["t0"] is None:
            live["t0"] = t
        live["t"] = t

    node.create_subscription(Clock, topics.CLOCK, on_clock, subscription_qos(topics.CLOCK, 10))
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    n = 0
    t_wall0 = time.monotonic()
    mode = None
    try:
        while not stop.is_set() and not sched.done:
            ex.spin_once(timeout_sec=0.002)
            if mode is None:
                if live["t"] is not None:
                    mode = "sim"
                    log.info(f"re-driving {len(sched.queue)} messages on the live sim time (from t={live['t0']:.3f} s)")
                elif time.monotonic() - t_wall0 > clock_timeout:
                    if sched.absolute:
                        raise BagError(f"no live {topics.CLOCK} after {clock_timeout} s: an exact re-drive "
                                       "needs a lock-step sim running")
                    mode = "wall"
                    t_wall0 = time.monotonic()
                    log.warn(f"no live /clock after {clock_timeout} s: re-driving on wall time")
                else:
                    continue
            if sched.absolute:
                elapsed = live["t"]
            else:
                elapsed = live["t"] - live["t0"] if mode == "sim" else time.monotonic() - t_wall0
            for topic, data in sched.pop_due(elapsed):
                publish(topic, data)
                n += 1
    finally:
        ex.remove_node(node)
    return n


if __name__ == "__main__":
    raise SystemExit(main())
