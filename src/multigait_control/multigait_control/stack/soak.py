"""The ``soak`` executable: the full stack in real time for N minutes under a random command profile.

    python -m multigait_control.soak --minutes 30 --out results/soak      # figures in results/soak/soak.json
    python -m multigait_control.soak --minutes 1 --bag /tmp/soak_bag      # keep the bag

What runs: sim (real time), policy and selector (FSM) on a private domain, the recorder on every
stack topic, and a user in this process that sends /cmd_vel at 20 Hz from a random profile
(forward speed uniform in [0, 2.5] m/s, yaw rate uniform in the range every committed policy
was trained on, each held for a uniform 2 to 10 s; seeded), and watches the streams.

What it prints (and writes as JSON):
    falls           the trunk tilted over 60 deg, or below 0.15 m for 1 s of sim time (counted once
                    until the trunk is back above 0.2 m and under 30 deg), each with its sim time,
                    the gait in force and the commands before and after the last change; after
                    ``--reset-after`` s down, the sim is restarted, as a person would pick the robot
                    up (the policy node restarts its history on the state time going back)
    dips            the trunk below 0.15 m for less than 1 s (a low gallop stride, not a fall)
    nan             messages with a non-finite value (/joint_states, /joint_command, /odom)
    rejected        commands the sim rejected (its /diagnostics ``commands_rejected``)
    rates           each node's stream rate (Hz), min and median over 10 s windows of wall time:
                    sim /joint_states and /odom, policy /joint_command, selector /gait_command
    rss_mb          each process's resident memory at the start (after 10 s) and at the end
    recorder        messages per topic in the bag, and /joint_states drops: stamps missing from
                    the bag's 5 ms grid between its first and last stamp, sim restarts excepted
    real_time_factor  sim time advanced / wall time from the sim's first /clock to its last, the
                    restarts of the sim excepted (a real-time sim that keeps up gives 1.0)
    late_commands   from the sim's /diagnostics (multigait_sim.timing), summed over the run:
                    control periods, those without a new /joint_command, commands applied more
                    than one period after their state, the seconds with a missed period, the
                    safe-stance entries and the wall time the sim held for late commands;
                    each fall also carries ``periods_missed_3s`` and ``delay_ms_max_3s``, the
                    same figures over the 3 s of sim time before it (a late policy, or not)
    cpu             from 10 s on (stack.cpu.CpuMeter): each process's CPU seconds per second of sim
                    time, and the machine's busy, steal and idle shares of all CPUs; ``saturated``
                    says the machine had no CPU left (a real-time factor under 1 is then the
                    machine's, if the stack's own need fits it)
Exit status 0 when the run completed, whatever it measured; 1 if a process died.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import threading
import time
from collections import defaultdict, deque
from pathlib import Path

import numpy as np

from multigait_control.core.falls import FallCheck, gravity_z, tilt_deg
from multigait_control.core.policy_file import load_policy_dir
from multigait_control.core.process_env import reexec_in_project_env
from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig
from multigait_control.stack.cpu import CpuMeter
from multigait_control.stack.demo import default_policy_dir, start_recorder, stop_recorder

WINDOW_S = 10.0
LATE_LOOKBACK_S = 3.0
UP_HEIGHT, UP_TILT_DEG = 0.20, 30.0


def random_schedule(minutes: float, seed: int, yaw_range: tuple[float, float],
                    vx_max: float = 2.5, hold_s: tuple[float, float] = (2.0, 10.0)) -> list[tuple[float, float, float]]:
    """[(start s, vx m/s, yaw rate rad/s)] covering ``minutes`` of wall time."""
    rng = np.random.default_rng(seed)
    out, t = [], 0.0
    while t < minutes * 60.0:
        out.append((t, float(rng.uniform(0.0, vx_max)), float(rng.uniform(*yaw_range))))
        t += float(rng.uniform(*hold_s))
    return out


def trained_yaw_range(policy_dir: str) -> tuple[float, float]:
    """The yaw-rate range every policy in ``policy_dir`` was trained on (their intersection)."""
    lo, hi = -math.inf, math.inf
    for pol in load_policy_dir(policy_dir).values():
        env = pol.metadata.get("training", {}).get("env_config", {})
        a, b = env.get("yaw_range", (-0.4, 0.4))
        lo, hi = max(lo, a), min(hi, b)
    return (lo, hi) if lo < hi else (0.0, 0.0)


def rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


class Watcher:
    """The soak's ROS side: sends /cmd_vel from the schedule, counts and checks the streams."""

    def __init__(self, schedule):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float32MultiArray

        from multigait_msgs_py import topics
        from multigait_msgs_py.codec import CodecError, gait_command_from_msg
        from multigait_msgs_py.rosutil import SpinningNode, stamp_to_sec

        self.schedule = schedule
        self._spinner = SpinningNode("soak")
        node = self._spinner.node
        self.lock = threading.Lock()
        self.counts = defaultdict(int)      # stream -> messages in the current window
        self.windows = defaultdict(list)    # stream -> rates of finished windows (Hz)
        self.window_start = time.monotonic()
        self.nan = defaultdict(int)
        self.rejected = 0
        # the sim's one-second timing reports: recent ones for the falls, and the run's sums
        self.timing_recent: deque = deque(maxlen=60)
        self.late = {"periods": 0, "periods_missed": 0, "commands_late": 0, "seconds": 0,
                     "seconds_with_missed_periods": 0, "paused_s": 0.0, "stance_entries": 0}
        self.falls, self.down_since, self.fall_log = 0, None, []
        self.dips, self.fall_check = 0, FallCheck()
        self.gait = None
        self.clock_s, self.clock_prev, self.sim_restarts = 0.0, None, 0
        # wall time (monotonic s) of the first and the latest /clock, and the wall time
        # between a sim's last clock and its restart's first: the real-time factor counts
        # the time the sim ran, not the start-up of the processes
        self.clock_wall0, self.clock_wall, self.restart_wall_s = None, None, 0.0
        self._index, self._t = 0, 0.0
        self._Twist = Twist
        self.pub = node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
        qos = topics.sensor_qos(200)

        def count(stream):
            with self.lock:
                self.counts[stream] += 1

        def finite(stream, *arrays):
            if not all(np.all(np.isfinite(np.asarray(a, float))) for a in arrays):
                self.nan[stream] += 1

        def on_js(m):
            count("sim /joint_states")
            finite(topics.JOINT_STATES, m.position, m.velocity, m.effort)

        def on_odom(m):
            count("sim /odom")
            p, q = m.pose.pose.position, m.pose.pose.orientation
            finite(topics.ODOM, [p.x, p.y, p.z, q.w, q.x, q.y, q.z])
            tilt = tilt_deg(q.w, q.x, q.y, q.z)
            t = stamp_to_sec(m.header.stamp)
            with self.lock:
                fell = self.fall_check.update(t, p.z, gravity_z((q.w, q.x, q.y, q.z)))
                if self.down_since is None and self.fall_check.dipped:
                    self.dips += 1
                if self.down_since is None and fell:
                    self.falls += 1
                    self.down_since = time.monotonic()
                    self.fall_log.append({"sim_t": round(t, 3), "gait": self.gait, **self.command_context(),
                                          "height": round(p.z, 3), "tilt_deg": round(tilt, 1),
                                          **self.timing_before(t)})
                elif self.down_since is not None and p.z > UP_HEIGHT and tilt < UP_TILT_DEG:
                    self.down_since = None

        def on_gait(m):
            count("selector /gait_command")
            try:
                c = gait_command_from_msg(m)
            except CodecError:
                return
            self.gait = c.label

        def on_cmd(m):
            count("policy /joint_command")
            finite(topics.JOINT_COMMAND, m.position)

        def on_clock(m):
            t, now = stamp_to_sec(m.clock), time.monotonic()
            with self.lock:
                if self.clock_prev is not None:
                    if t < self.clock_prev:
                        self.sim_restarts += 1
                        self.restart_wall_s += now - self.clock_wall
                    else:
                        self.clock_s += t - self.clock_prev
                else:
                    self.clock_wall0 = now
                self.clock_prev, self.clock_wall = t, now

        def on_diag(m):
            for st in m.status:
                if st.name == "multigait_sim":
                    values = {kv.key: kv.value for kv in st.values}
                    if "commands_rejected" in values:
                        self.rejected = max(self.rejected, int(values["commands_rejected"]))
                    if "periods_missed" in values:
                        self.add_timing(values)
                    if "safe stance" in st.message and "no /joint_command" in st.message:
                        with self.lock:
                            self.late["stance_entries"] += 1

        node.create_subscription(JointState, topics.JOINT_STATES, on_js, qos)
        node.create_subscription(Odometry, topics.ODOM, on_odom, qos)
        node.create_subscription(JointState, topics.JOINT_COMMAND, on_cmd, topics.command_qos(50))
        node.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, on_gait, topics.gait_qos(20))
        node.create_subscription(Clock, topics.CLOCK, on_clock, topics.clock_qos())
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diag, 50)
        self._spinner.start()

    def real_time_factor(self) -> float:
        """Sim time advanced / wall time between the first and the latest /clock, sim restarts excepted."""
        with self.lock:
            if self.clock_wall0 is None:
                return 0.0
            wall = self.clock_wall - self.clock_wall0 - self.restart_wall_s
            return self.clock_s / wall if wall > 0 else 0.0

    def add_timing(self, values: dict) -> None:
        """One of the sim's one-second timing reports (its /diagnostics values, as strings)."""
        missed, periods = int(values["periods_missed"]), int(values["periods"])
        if periods == 0:
            return  # no controller yet
        with self.lock:
            self.timing_recent.append((float(values["sim_time"]), missed, float(values["command_delay_ms_max"])))
            self.late["periods"] += periods
            self.late["periods_missed"] += missed
            self.late["commands_late"] += int(values["commands_late"])
            self.late["seconds"] += 1
            self.late["seconds_with_missed_periods"] += int(missed > 0)
            self.late["paused_s"] = round(self.late["paused_s"] + float(values.get("paused_s", 0.0)), 3)

    def timing_before(self, t: float) -> dict:
        """Missed periods and the largest command delay in the LATE_LOOKBACK_S before sim time t."""
        recent = [(m, d) for ts, m, d in self.timing_recent if t - LATE_LOOKBACK_S < ts <= t + 1e-6]
        return {"periods_missed_3s": sum(m for m, _ in recent),
                "delay_ms_max_3s": max((d for _, d in recent), default=None)}

    def command_context(self) -> dict:
        """The command in force, the one before it and the wall time since the change."""
        i, t = self._index, self._t
        prev = self.schedule[i - 1] if i > 0 else None
        return {"vx_cmd": round(self.schedule[i][1], 3), "wz_cmd": round(self.schedule[i][2], 3),
                "vx_before": round(prev[1], 3) if prev else None, "since_change_s": round(t - self.schedule[i][0], 2)}

    def send(self, t: float) -> None:
        """Publish the schedule's command at wall time ``t`` (s from the start)."""
        i = max(k for k, seg in enumerate(self.schedule) if seg[0] <= t) if t >= 0 else 0
        self._index, self._t = i, t
        msg = self._Twist()
        msg.linear.x, msg.angular.z = self.schedule[i][1], self.schedule[i][2]
        self.pub.publish(msg)

    def roll_window(self) -> None:
        now = time.monotonic()
        with self.lock:
            dt = now - self.window_start
            for stream in ("sim /joint_states", "sim /odom", "policy /joint_command", "selector /gait_command"):
                self.windows[stream].append(self.counts.pop(stream, 0) / dt)
            self.window_start = now

    def down_for(self) -> float:
        with self.lock:
            return 0.0 if self.down_since is None else time.monotonic() - self.down_since

    def picked_up(self) -> None:
        with self.lock:
            self.down_since = None

    def close(self) -> None:
        self._spinner.close()


def bag_figures(bag: str) -> dict:
    """Messages per topic and /joint_states stamps missing from the bag (5 ms grid, per sim run)."""
    from multigait_control.bags.reader import Bag
    from multigait_control.bags.types import cdr_stamp_ns
    from multigait_msgs_py import topics

    with Bag(bag) as b:
        counts = {t: info.count for t, info in b.topics.items()}
        stamps = [cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES])]
    runs, cur = [], []
    for s in stamps:  # a sim restart starts a new run at t = 0
        if cur and s < cur[-1] - 1_000_000_000:
            runs.append(cur)
            cur = []
        cur.append(s)
    runs.append(cur)
    missing = 0
    for r in runs:
        u = np.unique(np.array(r, np.int64))
        if u.size > 1:
            missing += int(round((u[-1] - u[0]) / 5_000_000)) + 1 - u.size
    return {"messages": counts, "joint_states_missing": missing, "joint_states_recorded": len(stamps)}


def _summary_lines(res: dict) -> list[str]:
    lines = [f"soak: {res['minutes']:.1f} min, real-time factor {res['real_time_factor']:.3f}, "
             f"falls {res['falls']} (dips under 0.15 m shorter than 1 s: {res['dips']}), "
             f"NaN messages {sum(res['nan'].values())}, rejected commands {res['rejected']}"]
    late = res.get("late_commands")
    if late and late["periods"]:
        after = sum(1 for f in res["fall_log"] if f.get("periods_missed_3s"))
        lines.append(f"  late commands: {late['periods_missed']} of {late['periods']} control periods without a new "
                     f"command, in {late['seconds_with_missed_periods']} of {late['seconds']} s; "
                     f"{after} of {res['falls']} falls had one in the {LATE_LOOKBACK_S:g} s before; "
                     f"safe stance entered {late['stance_entries']} times; physics held {late['paused_s']:.1f} s")
    for stream, r in res["rates"].items():
        lines.append(f"  {stream:24s} min {r['min']:7.1f} Hz  median {r['median']:7.1f} Hz (10 s windows)")
    for name, (a, b) in res["rss_mb"].items():
        lines.append(f"  RSS {name:10s} {a:7.1f} MB at start -> {b:7.1f} MB at end")
    cpu = res.get("cpu")
    if cpu:
        per = ", ".join(f"{n} {'-' if v is None else f'{v:.2f}'}" for n, v in cpu["per_sim_s"].items())
        lines.append(f"  CPU s per sim s: {per}")
        m = cpu["machine"]
        if m:
            lines.append(f"  machine ({cpu['cores']} CPUs): busy {m['busy']:.0%}, stolen by the host {m['steal']:.0%}, "
                         f"idle {m['idle']:.0%}{' (saturated)' if cpu['saturated'] else ''}")
    rec = res.get("recorder")
    if rec:
        lines.append(f"  recorder: {rec['joint_states_recorded']} /joint_states, "
                     f"{rec['joint_states_missing']} missing; {sum(rec['messages'].values())} messages in all")
    return lines


def run(minutes: float, seed: int, out_dir: Path, bag: str | None, reset_after: float, policy_dir: str,
        max_command_delay_ms: float | None = None, loop_nice: int = StackConfig.loop_nice) -> int:
    out_dir.mkdir(parents=True, exist_ok=True)
    keep_bag = bag is not None
    tmp = None
    if bag is None:
        tmp = tempfile.TemporaryDirectory(prefix="soak_")
        bag = os.path.join(tmp.name, "bag")
    schedule = random_schedule(minutes, seed, trained_yaw_range(policy_dir))
    extra = {} if max_command_delay_ms is None else {"max_command_delay_ms": max_command_delay_ms}
    cfg = StackConfig(mode="realtime", selector="fsm", policy_dir=policy_dir, seed=seed, extra_sim_params=extra,
                      loop_nice=loop_nice)
    stack = Stack(cfg, log_dir=str(out_dir / "logs"))
    recorder = start_recorder(bag, stack.env, out_dir / "logs")
    os.environ["ROS_DOMAIN_ID"] = stack.env["ROS_DOMAIN_ID"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    watcher = Watcher(schedule)
    code, rss0 = 0, {}
    meter, cpu = CpuMeter(), None

    def pids() -> dict[str, int]:
        """The processes measured (memory, CPU): the stack's, the recorder and this one."""
        return {**{n: p.pid for n, p in stack.procs.items()}, "record": recorder.pid, "soak": os.getpid()}
    print(f"soak: {minutes:g} min on ROS_DOMAIN_ID={stack.env['ROS_DOMAIN_ID']}, {len(schedule)} commands, "
          f"logs in {out_dir / 'logs'}", flush=True)
    t0 = time.monotonic()
    try:
        stack.start()
        next_window = t0 + WINDOW_S
        while (now := time.monotonic()) - t0 < minutes * 60.0:
            watcher.send(now - t0)
            if now >= next_window:
                watcher.roll_window()
                next_window += WINDOW_S
                if not rss0:
                    rss0 = {n: rss_mb(pid) for n, pid in pids().items()}
                    meter.start(pids(), watcher.clock_s)
                if int(now - t0) % 60 < WINDOW_S:
                    print(f"  {now - t0:6.0f} s: falls {watcher.falls}, sim time {watcher.clock_s:.0f} s", flush=True)
            if watcher.down_for() > reset_after:
                print(f"  {now - t0:6.0f} s: down for {reset_after:g} s: restarting the sim", flush=True)
                stack.restart("sim")
                watcher.picked_up()
            dead = stack.dead()
            if dead:
                print(f"soak: {dead} exited; stopping", file=sys.stderr)
                code = 1
                break
            time.sleep(0.05)
        wall = time.monotonic() - t0
        rss1 = {n: rss_mb(pid) for n, pid in pids().items()}
        if meter.started:
            cpu = meter.stop(pids(), watcher.clock_s)
    finally:
        stack.stop()
        stop_recorder(recorder, bag, who="soak")
        watcher.close()
    rates = {s: {"min": float(min(v)), "median": float(np.median(v))} for s, v in watcher.windows.items() if v}
    res = {
        "minutes": wall / 60.0, "seed": seed, "commands": len(schedule), "max_command_delay_ms": max_command_delay_ms,
        "falls": watcher.falls, "dips": watcher.dips, "fall_log": watcher.fall_log,
        "sim_restarts": watcher.sim_restarts, "nan": dict(watcher.nan), "rejected": watcher.rejected,
        "rates": rates, "rss_mb": {n: (rss0.get(n) or 0.0, rss1.get(n) or 0.0) for n in rss1},
        "real_time_factor": watcher.real_time_factor(), "loop_nice": cfg.loop_nice,
        "late_commands": dict(watcher.late), "cpu": cpu,
    }
    try:
        res["recorder"] = bag_figures(bag)
    except Exception as exc:  # noqa: BLE001 - the figures so far are still worth writing
        res["recorder"] = None
        res["recorder_error"] = str(exc)
    if keep_bag:
        res["bag"] = bag
    (out_dir / "soak.json").write_text(json.dumps(res, indent=1))
    print("\n".join(_summary_lines(res)))
    print(f"soak: wrote {out_dir / 'soak.json'}")
    if tmp is not None:
        tmp.cleanup()
    return code


def main(argv=None) -> int:
    if argv is None:
        reexec_in_project_env()  # started by another venv's Python: this one's libraries first
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/soak", help="folder for soak.json and the logs")
    ap.add_argument("--bag", default=None, help="keep the recorded bag here (default: a temporary one, deleted)")
    ap.add_argument("--reset-after", type=float, default=5.0, help="restart the sim after the robot is down this long")
    ap.add_argument("--policy-dir", default="")
    ap.add_argument("--max-command-delay-ms", type=float, default=None,
                    help="the sim's max_command_delay_ms: hold the physics for a command this late "
                         "(0: off; default: the sim's)")
    ap.add_argument("--loop-nice", type=int, default=StackConfig.loop_nice,
                    help="nice of the sim, policy and selector (StackConfig.loop_nice; 0: leave them)")
    a = ap.parse_args(argv)
    if not -20 <= a.loop_nice <= 19:
        ap.error("--loop-nice must be in -20..19")
    if a.minutes <= 0:
        ap.error("--minutes must be > 0")
    if a.max_command_delay_ms is not None and not a.max_command_delay_ms >= 0:
        ap.error("--max-command-delay-ms must be >= 0")
    if a.bag and Path(a.bag).exists():
        print(f"soak: {a.bag} exists already (a bag is never overwritten)", file=sys.stderr)
        return 2
    return run(a.minutes, a.seed, Path(a.out), a.bag, a.reset_after, a.policy_dir or default_policy_dir(),
               a.max_command_delay_ms, a.loop_nice)


if __name__ == "__main__":
    raise SystemExit(main())
