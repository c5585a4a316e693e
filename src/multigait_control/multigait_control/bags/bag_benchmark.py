"""Recorder benchmark: CPU use, lag and drops of ``record`` under the stack's message load.

    python -m multigait_control.bags.bag_benchmark [--seconds 10] [--js-rate 1000] [--storage mcap]
    python -m multigait_control.bags.record --benchmark [same options]

Starts the recorder as a subprocess, then publishes from this process, paced by the wall
clock: /joint_states at ``--js-rate`` Hz (default 1 kHz), /imu 500 Hz, /clock 250 Hz,
/odom, /foot_contacts, /joint_command, /gait_phase 50 Hz, /cmd_vel 10 Hz, /height_map and
/gait_command 5 Hz. Every message carries a unique stamp. After SIGINT it reads the bag
back and prints, per topic, sent / recorded / dropped, the recorder's CPU use (user+system
time over the recording, % of one core), its lag (callback time minus middleware receive
time: p50/p99/max ms) and the achieved publish rate. Exit status 1 if anything was dropped.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import NS, cdr_stamp_ns, header_first
from multigait_control.core.process_env import project_env, reexec_in_project_env
from multigait_msgs_py import topics

#: (topic, rate Hz) published besides /joint_states
LOAD = ((topics.IMU, 500), (topics.CLOCK, 250), (topics.ODOM, 50), (topics.FOOT_CONTACTS, 50),
        (topics.JOINT_COMMAND, 50), (topics.GAIT_PHASE, 50), (topics.CMD_VEL, 10), (topics.HEIGHT_MAP, 5),
        (topics.GAIT_COMMAND, 5))


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        f = fh.read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def _messages():
    """Message factories per topic: k -> a message stamped k ms (headerless: labelled by k)."""
    import numpy as np
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState

    from multigait_msgs_py import robot
    from multigait_msgs_py.codec import GaitCommand, gait_command_msg, labelled_msg
    from multigait_msgs_py.rosutil import to_stamp

    def js(k):
        m = JointState()
        m.header.stamp = to_stamp(k * 1e-3)
        m.name = list(robot.JOINT_NAMES)
        m.position = m.velocity = m.effort = [0.1 * k] * 12
        return m

    def stamped(cls):
        def make(k):
            m = cls()
            m.header.stamp = to_stamp(k * 1e-3)
            return m
        return make

    def twist(k):
        m = Twist()
        m.linear.x = float(k)
        return m

    gait = gait_command_msg(GaitCommand.for_gait("trot"))
    return {
        topics.JOINT_STATES: (JointState, js),
        topics.IMU: (Imu, stamped(Imu)),
        topics.ODOM: (Odometry, stamped(Odometry)),
        topics.CLOCK: (Clock, lambda k: Clock(clock=to_stamp(k * 1e-3))),
        topics.JOINT_COMMAND: (JointState, js),
        topics.CMD_VEL: (Twist, twist),
        topics.FOOT_CONTACTS: (type(gait), lambda k: labelled_msg([("force", np.full(4, k)), ("contact", np.ones(4))])),
        topics.GAIT_PHASE: (type(gait), lambda k: labelled_msg([("signal", np.zeros(8)), ("phase", np.full(4, k)),
                                                                ("swing", np.zeros(4))])),
        topics.HEIGHT_MAP: (type(gait), lambda k: labelled_msg([("height", np.full(91, float(k)))])),
        topics.GAIT_COMMAND: (type(gait), lambda k: gait),
    }


def run(seconds: float, js_rate: float, storage: str, out_dir: Path) -> dict:
    import rclpy

    from multigait_control.bags.ros import subscription_qos

    bag = out_dir / "bench_bag"
    stats = out_dir / "stats.json"
    rec = subprocess.Popen([sys.executable, "-m", "multigait_control.bags.record", "-o", str(bag), "--storage", storage,
                            "--stats", str(stats)], stderr=subprocess.PIPE, text=True, env=project_env())
    rclpy.init()
    node = rclpy.create_node("bag_benchmark")
    makers = _messages()
    rates = dict(LOAD, **{topics.JOINT_STATES: js_rate})
    pubs = {t: node.create_publisher(makers[t][0], t, subscription_qos(t, 50)) for t in rates}
    # wait until the recorder's subscriptions see this process's publishers (see record.report_matches)
    seen, t_end = set(), time.monotonic() + 60
    fd, text = rec.stderr.fileno(), ""
    while len(seen) < len(pubs) and time.monotonic() < t_end and rec.poll() is None:
        # why: the raw fd with select, so a silent recorder cannot block past the deadline
        if select.select([fd], [], [], 0.2)[0]:
            text += os.read(fd, 65536).decode(errors="replace")
        seen.update(t for t in pubs if f"]: {t}: 1 publisher" in text)
    if len(seen) < len(pubs):
        rec.kill()
        node.destroy_node()
        rclpy.try_shutdown()
        raise RuntimeError(f"recorder did not match {set(pubs) - seen}")
    sent = {t: 0 for t in pubs}
    period = 1e-3  # a 1 kHz base tick; topic t is published every round(1000 / rate) ticks
    every = {t: max(1, round(1.0 / (r * period))) for t, r in rates.items()}
    cpu0, w0 = _cpu_s(rec.pid), time.monotonic()
    t0 = time.perf_counter()
    n_ticks = int(seconds / period)
    js_every = 1.0 / js_rate
    k_js = 0
    for tick in range(n_ticks):
        target = t0 + tick * period
        while time.perf_counter() < target:
            pass
        while k_js * js_every <= tick * period + 1e-12:  # /joint_states may run faster than the tick
            pubs[topics.JOINT_STATES].publish(makers[topics.JOINT_STATES][1](sent[topics.JOINT_STATES]))
            sent[topics.JOINT_STATES] += 1
            k_js += 1
        for t, e in every.items():
            if t != topics.JOINT_STATES and tick % e == 0:
                pubs[t].publish(makers[t][1](sent[t]))
                sent[t] += 1
    wall_pub = time.perf_counter() - t0
    time.sleep(0.5)
    cpu1, w1 = _cpu_s(rec.pid), time.monotonic()
    rec.send_signal(signal.SIGINT)
    _, err = rec.communicate(timeout=60)
    node.destroy_node()
    rclpy.try_shutdown()
    st = json.loads(stats.read_text())
    recorded, unique_ok = {}, {}
    with Bag(bag) as b:
        for t in pubs:
            stamps = [cdr_stamp_ns(d) for *_, d in b.messages([t])] if t in b.topics else []
            recorded[t] = len(stamps)
            if header_first(topics.TOPIC_TYPES[t]):
                unique_ok[t] = stamps == [k * NS // 1000 for k in range(sent[t])]
    return {
        "seconds": seconds, "storage": storage, "js_rate_hz": js_rate,
        "publish_rate_js_hz": sent[topics.JOINT_STATES] / wall_pub,
        "total_rate_hz": sum(sent.values()) / wall_pub,
        "sent": sent, "recorded": recorded, "dropped": {t: sent[t] - recorded[t] for t in sent},
        "stamps_in_order_and_complete": unique_ok,
        "recorder_cpu_percent_of_one_core": 100.0 * (cpu1 - cpu0) / (w1 - w0),
        "recorder_lag_ms": st["lag"], "recorder_exit": rec.returncode,
        "bag_bytes": sum(f.stat().st_size for f in bag.iterdir()),
    }


def main(argv: list[str] | None = None) -> int:
    if argv is None:
        reexec_in_project_env()  # started by another venv's Python: this one's libraries first
    p = argparse.ArgumentParser(prog="bag_benchmark", description=__doc__.split("\n")[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--js-rate", type=float, default=1000.0)
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--json", help="also write the figures to this file")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        res = run(args.seconds, args.js_rate, args.storage, Path(tmp))
    drops = sum(res["dropped"].values())
    print(f"recorder benchmark ({res['storage']}, {res['seconds']:.0f} s): /joint_states at "
          f"{res['publish_rate_js_hz']:.0f} Hz, {res['total_rate_hz']:.0f} msg/s in all")
    for t in res["sent"]:
        print(f"  {t:15s} sent {res['sent'][t]:6d} recorded {res['recorded'][t]:6d} dropped {res['dropped'][t]}")
    lag = res["recorder_lag_ms"]
    print(f"  recorder CPU {res['recorder_cpu_percent_of_one_core']:.1f} % of one core; lag p50 {lag['p50_ms']:.2f} "
          f"ms, p99 {lag['p99_ms']:.2f} ms, max {lag['max_ms']:.2f} ms; bag {res['bag_bytes'] / 1e6:.1f} MB")
    print(f"  drops: {drops} (requirement: 0)")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0 if drops == 0 and all(res["stamps_in_order_and_complete"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
