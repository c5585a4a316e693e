"""Headless demo: the full stack in lock-step, a forward-speed ramp from standing to the top of
the gaits' feasible ranges and back, the learned selector (or the FSM) choosing walk, trot and
gallop; a printed summary, PNG plots and a bag of every topic.

    python -m multigait_control.stack.demo                   # results/demo/, bags/<time>/
    python -m multigait_control.stack.demo --selector fsm    # the same profile under Table 5's FSM
    python -m multigait_control.stack.demo --profile steps --out /tmp/demo --no-record

``--selector auto`` (the default) runs the learned selector when ``policies/selector.pt`` was
trained over the installed gait policies, and says why it runs the FSM otherwise. The sim
holds t = 0 until the policy node, this process's collector (and the recorder) all subscribe,
so the summary and the bag cover the run from its first step; into a lock-step stack of the
same seed and starting pose (``bringup --mode lockstep --selector none --exact-redrive --seed
<seed> --init-noise 0.1``) the bag can be re-driven exactly (``replay bags/<time> --redrive --exact``).

Needs the trained policies (policies/walk.pt, trot.pt, gallop.pt); without them it stops
at once and names what is missing.
"""

from __future__ import annotations

import argparse
import atexit
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from multigait_control.core.paths import REPO
from multigait_control.core.paths import policy_dir as default_policy_dir
from multigait_control.core.policy_file import PolicyIncompatible, load_policy_dir
from multigait_control.core.process_env import reexec_in_project_env
from multigait_control.core.profiles import VelocityProfile
from multigait_control.core.selection import learned_selector_available
from multigait_control.nodes.selector import PARAMS as SELECTOR_PARAMS
from multigait_control.stack import demo_report
from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig

#: rad: the demo's robot starts each joint within this of the nominal pose, drawn from --seed, so
#: that runs of different seeds differ (on flat ground nothing else in the sim is random) and
#: runs of one seed are identical.
INIT_NOISE = 0.1


@dataclass
class Trace:
    """What the demo records, on sim time (s)."""

    odom_t: list = field(default_factory=list)
    odom_v: list = field(default_factory=list)  # body-frame forward speed (m/s)
    odom_z: list = field(default_factory=list)  # trunk height (m)
    js_t: list = field(default_factory=list)
    js_qd: list = field(default_factory=list)
    js_tau: list = field(default_factory=list)
    gait_t: list = field(default_factory=list)
    gait: list = field(default_factory=list)  # (name, frequency)
    odom_src: list = field(default_factory=list)  # the publisher's wall stamp of each /odom (ns)
    gait_src: list = field(default_factory=list)  # and of each /gait_command
    cmd_wall: list = field(default_factory=list)
    cmd_v: list = field(default_factory=list)
    applied_t: list = field(default_factory=list)  # /cmd_vel_applied: the command of each tick
    applied_v: list = field(default_factory=list)

    def resolve_gait_times(self, period: float | None = None) -> None:
        """Put each /gait_command at the sim time of the last /odom published before it, then,
        with the selector's ``period`` (s), at the nearest tick of its grid.

        /gait_command carries no stamp. Stamping it with the sim time of the last /odom this
        process had read made it run ahead under load: a starved executor takes one message per
        topic in turn, so a 5 Hz topic's backlog drains ten times faster than a 50 Hz one's (a
        switch the selector made at 5.4 s of sim time read as 4.4 s). The publishers' wall
        stamps (rmw source timestamps) order the two streams as they were sent. The lock-step
        sim runs up to a gait delay ahead of the selector and sends /clock before /odom, so that
        /odom lies a control period or so either side of the tick; the grid (as the policy node
        places a /gait_command) makes the times, and two runs' reports, exact."""
        src, gsrc = np.asarray(self.odom_src, float), np.asarray(self.gait_src, float)
        if not len(self.gait) or len(src) != len(self.odom_t) or len(gsrc) != len(self.gait) \
                or not (np.all(src > 0) and np.all(gsrc > 0)):
            return  # an rmw without source timestamps: keep the reading-time stamps
        k = np.searchsorted(src, gsrc, side="right") - 1
        t = np.asarray(self.odom_t, float)
        self.gait_t = [float(t[i]) if i >= 0 else 0.0 for i in k]
        if period:
            self.gait_t = [round(float(np.round(x / period) * period), 9) for x in self.gait_t]

    def until(self, t_end: float) -> Trace:
        """The trace up to sim time t_end (s): the stack runs on while the demo stops it."""
        def cut(times, *series):
            k = int(np.searchsorted(np.asarray(times, float), t_end, side="right"))
            return [list(x[:k]) for x in (times, *series)]

        out = Trace()
        out.odom_t, out.odom_v, out.odom_z = cut(self.odom_t, self.odom_v, self.odom_z)
        out.js_t, out.js_qd, out.js_tau = cut(self.js_t, self.js_qd, self.js_tau)
        out.gait_t, out.gait = cut(self.gait_t, self.gait)
        out.cmd_wall, out.cmd_v = cut(self.cmd_wall, self.cmd_v)
        out.applied_t, out.applied_v = cut(self.applied_t, self.applied_v)
        return out


class Collector:
    """A ROS node in this process that records the topics the summary needs."""

    def __init__(self, trace: Trace):
        from geometry_msgs.msg import Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float32MultiArray

        from multigait_msgs_py import topics
        from multigait_msgs_py.codec import CodecError, gait_command_from_msg
        from multigait_msgs_py.rosutil import SpinningNode, stamp_to_sec

        self.trace = trace
        self._spinner = SpinningNode("demo_collector")
        self.node = self._spinner.node
        self.last_t = 0.0
        tr = trace

        # The lock-step sim re-sends the state it waits on (a late command): one sample per stamp.
        def on_odom(m, info):
            t = stamp_to_sec(m.header.stamp)
            if tr.odom_t and t == tr.odom_t[-1]:
                return
            tr.odom_src.append(info.get("source_timestamp", 0))
            tr.odom_t.append(t)
            tr.odom_v.append(m.twist.twist.linear.x)
            tr.odom_z.append(m.pose.pose.position.z)
            self.last_t = t

        def on_js(m):
            if tr.js_t and stamp_to_sec(m.header.stamp) == tr.js_t[-1]:
                return
            tr.js_t.append(stamp_to_sec(m.header.stamp))
            tr.js_qd.append(list(m.velocity))
            tr.js_tau.append(list(m.effort))

        def on_gait(m, info):
            try:
                c = gait_command_from_msg(m)
            except CodecError:
                return
            tr.gait_src.append(info.get("source_timestamp", 0))
            tr.gait_t.append(self.last_t)
            tr.gait.append((c.active_gait, round(c.frequency, 3)))

        def on_applied(m):
            tr.applied_t.append(stamp_to_sec(m.header.stamp))
            tr.applied_v.append(m.twist.linear.x)

        def on_cmd(m):
            tr.cmd_wall.append(self.last_t)
            tr.cmd_v.append(m.linear.x)

        qos = topics.sensor_qos(depth=1000)
        self.node.create_subscription(Odometry, topics.ODOM, on_odom, qos)
        self.node.create_subscription(JointState, topics.JOINT_STATES, on_js, qos)
        self.node.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, on_gait, topics.gait_qos(50))
        self.node.create_subscription(Twist, topics.CMD_VEL, on_cmd, topics.command_qos())
        # what each tick applied: counted among the listeners the lock-step stack waits for
        self.node.create_subscription(TwistStamped, topics.CMD_VEL_APPLIED, on_applied, topics.command_qos(1000))
        self.node.create_subscription(TwistStamped, topics.CMD_VEL_STAMPED, lambda m: None, topics.command_qos(1000))
        self._spinner.start()

    def close(self):
        self._spinner.close()


def start_recorder(bag: str, env: dict, log_dir: Path) -> subprocess.Popen:
    """The recorder on the stack's domain, started (and subscribed) before the stack."""
    log_dir.mkdir(parents=True, exist_ok=True)
    log = log_dir / "record.log"
    with open(log, "w") as f:
        p = subprocess.Popen([sys.executable, "-m", "multigait_control.bags.record", "-o", bag], env=env,
                             stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and p.poll() is None and "recording" not in log.read_text():
        time.sleep(0.1)
    return p


def stop_recorder(p: subprocess.Popen | None, bag: str, who: str = "demo") -> None:
    """Close the bag (SIGINT, as Ctrl-C would) after the stack has stopped publishing."""
    if p is None or getattr(p, "stopped", False):
        return
    p.stopped = True
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    try:
        code = p.wait(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        code = p.wait()
    if code == 0:
        print(f"{who}: recorded {bag} (analyze: python -m multigait_control.bags.analyze {bag} -o <dir>)")
    else:
        print(f"{who}: the recorder exited with {code}; see its log", file=sys.stderr)


def choose_selector(requested: str, policy_dir: str) -> tuple[str, str]:
    """(selector mode to run, a line saying why) for ``--selector`` auto, learned or fsm."""
    if requested == "fsm":
        return "fsm", "the FSM of Table 5, as asked"
    sel, why = learned_selector_available(policy_dir)
    if sel is not None:
        return "learned", f"the learned selector ({Path(policy_dir) / 'selector.pt'})"
    if requested == "learned":
        raise SystemExit(f"demo: cannot start: --selector learned, but {why}")
    return "fsm", f"the FSM of Table 5: no learned selector to run ({why})"


def default_bag() -> str:
    """A new bag folder under the repo's git-ignored bags/, named by the wall-clock time."""
    return str(REPO / "bags" / time.strftime("%Y%m%d-%H%M%S"))


def main(argv=None) -> int:
    if argv is None:
        reexec_in_project_env()  # started by another venv's Python: this one's libraries first
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default="ramp")
    ap.add_argument("--policy-dir", default="")
    ap.add_argument("--selector", choices=("auto", "learned", "fsm"), default="auto",
                    help="auto: the learned selector where selector.pt matches the gait policies, else the FSM")
    ap.add_argument("--out", default=str(REPO / "results" / "demo"))
    ap.add_argument("--seed", type=int, default=0,
                    help="the sim's seed: with --init-noise, the robot's starting pose (the same seed, the same run)")
    ap.add_argument("--init-noise", type=float, default=INIT_NOISE, metavar="RAD",
                    help=f"each joint starts within this of the nominal pose (default {INIT_NOISE}, as the gait "
                         "policies' training resets; 0: the nominal pose)")
    ap.add_argument("--timeout", type=float, default=900.0, help="wall-clock limit (s)")
    ap.add_argument("--record", default=None, metavar="BAG",
                    help="record every topic to this new bag (default: bags/<date-time>/)")
    ap.add_argument("--no-record", action="store_true", help="record no bag")
    StackConfig.add_foxglove_argument(ap)
    a = ap.parse_args(argv)
    policy_dir = a.policy_dir or default_policy_dir()
    try:
        load_policy_dir(policy_dir)
    except PolicyIncompatible as exc:
        print(f"demo: cannot start: {exc}", file=sys.stderr)
        return 2
    selector, why = choose_selector(a.selector, policy_dir)
    profile = VelocityProfile.load(a.profile)
    out_dir = Path(a.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    bag = "" if a.no_record else (a.record or default_bag())
    if bag and Path(bag).exists():
        print(f"demo: cannot start: {bag} exists already (a bag is never overwritten)", file=sys.stderr)
        return 2
    if bag:
        Path(bag).parent.mkdir(parents=True, exist_ok=True)
    if a.init_noise < 0:
        print(f"demo: cannot start: --init-noise must be >= 0 rad, got {a.init_noise}", file=sys.stderr)
        return 2
    cfg = StackConfig(mode="lockstep", selector=selector, policy_dir=policy_dir, profile=a.profile, seed=a.seed,
                      init_noise=a.init_noise,
                      wait_subscribers=3 if bag else 2,  # the policy node, the collector, the recorder
                      foxglove=a.foxglove)
    stack = Stack(cfg, log_dir=str(out_dir / "logs"))
    recorder = start_recorder(bag, stack.env, out_dir / "logs") if bag else None
    atexit.register(stop_recorder, recorder, bag)  # Ctrl-C too: the bag is closed readable
    if recorder is not None and recorder.poll() is not None:
        print(f"demo: the recorder exited at once; see {out_dir / 'logs' / 'record.log'}", file=sys.stderr)
        return 1
    # The collector joins the stack's private domain: rclpy reads it at init.
    os.environ["ROS_DOMAIN_ID"] = stack.env["ROS_DOMAIN_ID"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    trace = Trace()
    collector = Collector(trace)
    print(f"demo: {why}; lock-step stack on ROS_DOMAIN_ID={stack.env['ROS_DOMAIN_ID']}, profile {a.profile} "
          f"({profile.duration:.0f} s of sim time){f', recording {bag}' if bag else ''}; logs in {out_dir / 'logs'}")
    t_wall = time.monotonic()
    t0 = None
    last_shown = -1
    with stack:
        while time.monotonic() - t_wall < a.timeout:
            time.sleep(0.5)
            if t0 is None and trace.cmd_wall:
                t0 = 0.0  # a lock-step profile starts at sim time 0 (bring-up passes --start 0)
            dead = stack.dead()
            if any(n != "profile" for n in dead):
                print(f"demo: {dead} exited early; see {out_dir / 'logs'}", file=sys.stderr)
                collector.close()
                stop_recorder(recorder, bag)
                return 1
            if t0 is not None and collector.last_t > t0 + profile.duration + 0.5:
                break
            shown = int(collector.last_t // 5)
            if shown != last_shown:
                last_shown = shown
                gait = f"{trace.gait[-1][0]} {trace.gait[-1][1]} Hz" if trace.gait else "-"
                v = trace.odom_v[-1] if trace.odom_v else 0.0
                print(f"  sim t {collector.last_t:5.1f} / {profile.duration:.0f} s  {gait:16s} v {v:5.2f} m/s  "
                      f"(wall {time.monotonic() - t_wall:4.0f} s)", flush=True)
        else:
            print("demo: wall-clock limit reached", file=sys.stderr)
    collector.close()
    stop_recorder(recorder, bag)
    wall = time.monotonic() - t_wall
    if t0 is None:
        print("demo: the command profile never started", file=sys.stderr)
        return 1
    trace.resolve_gait_times(SELECTOR_PARAMS["period"])
    trace = trace.until(t0 + profile.duration + 0.5)
    summary = demo_report.summarise(trace, profile, t0)
    summary["selector"] = selector
    summary["bag"] = bag or None
    summary["wall_time_s"] = round(wall, 1)
    summary["real_time_factor"] = round(summary["duration_s"] / wall, 2)
    plots = demo_report.plot(trace, profile, t0, summary, out_dir, selector)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    demo_report.print_summary(summary, selector)
    print(f"wrote {out_dir / 'summary.json'} and {', '.join(str(p) for p in plots)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
