"""Headless demo: the full stack in lock-step, a forward-speed ramp through all of Table 5's
ranges, the FSM choosing walk, trot and gallop; a printed summary and PNG plots.

    python -m multigait_control.stack.demo                 # results/demo/
    python -m multigait_control.stack.demo --profile steps --out /tmp/demo
    python -m multigait_control.stack.demo --record bags/demo   # and a rosbag2 bag of every topic

The sim holds t = 0 until the policy node, this process's collector (and the recorder)
all subscribe, so the summary and the bag cover the run from its first step; with one
seed the bag can be re-driven exactly (``replay bags/demo --redrive --exact``).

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

from multigait_control.core import metrics
from multigait_control.core.paths import REPO
from multigait_control.core.paths import policy_dir as default_policy_dir
from multigait_control.core.policy_file import PolicyIncompatible, load_policy_dir
from multigait_control.core.process_env import reexec_in_project_env
from multigait_control.core.profiles import VelocityProfile
from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.pd import PDConfig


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
    cmd_wall: list = field(default_factory=list)
    cmd_v: list = field(default_factory=list)
    applied_t: list = field(default_factory=list)  # /cmd_vel_applied: the command of each tick
    applied_v: list = field(default_factory=list)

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

        def on_odom(m):
            t = stamp_to_sec(m.header.stamp)
            tr.odom_t.append(t)
            tr.odom_v.append(m.twist.twist.linear.x)
            tr.odom_z.append(m.pose.pose.position.z)
            self.last_t = t

        def on_js(m):
            tr.js_t.append(stamp_to_sec(m.header.stamp))
            tr.js_qd.append(list(m.velocity))
            tr.js_tau.append(list(m.effort))

        def on_gait(m):
            try:
                c = gait_command_from_msg(m)
            except CodecError:
                return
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


def command_at(profile: VelocityProfile, t: np.ndarray, t0: float) -> np.ndarray:
    return np.array([profile.command(max(x - t0, 0.0))[0] for x in t])


def summarise(tr: Trace, profile: VelocityProfile, t0: float) -> dict:
    """Per gait: share of time, mean speed, tracking RMSE, CoT; and the gait switches."""
    ot = np.array(tr.odom_t)
    ov = np.array(tr.odom_v)
    cmd = command_at(profile, ot, t0)
    gt = np.array(tr.gait_t)
    gait_at = [tr.gait[max(int(np.searchsorted(gt, t, side="right")) - 1, 0)] if len(gt) else ("none", 0.0)
               for t in ot]
    jt = np.array(tr.js_t)
    power = metrics.joint_power(np.array(tr.js_qd), np.array(tr.js_tau)) if len(jt) else np.zeros(0)
    power_at_odom = np.interp(ot, jt, power) if len(jt) else np.zeros_like(ot)
    out = {"duration_s": float(ot[-1] - ot[0]) if len(ot) > 1 else 0.0, "gaits": {}, "switches": []}
    names = np.array([g[0] for g in gait_at])
    for g in GAIT_NAMES:
        sel = names == g
        if not sel.any():
            out["gaits"][g] = {"share": 0.0}
            continue
        out["gaits"][g] = {
            "share": float(sel.mean()),
            "mean_speed": float(ov[sel].mean()),
            "mean_command": float(cmd[sel].mean()),
            "tracking_rmse": metrics.tracking_rmse(ov[sel], cmd[sel]),
            "cot": metrics.mean_cot(power_at_odom[sel], robot.NOMINAL_MASS, ov[sel]),
        }
        js_sel = np.isin(np.searchsorted(ot, jt).clip(0, len(ot) - 1), np.flatnonzero(sel))
        if js_sel.sum() >= 2:
            # The sim's default joint dynamics: the demo starts the sim without joint parameters.
            out["gaits"][g]["power"] = metrics.power_breakdown(
                np.array(tr.js_qd)[js_sel], np.array(tr.js_tau)[js_sel], robot.NOMINAL_MASS,
                np.interp(jt[js_sel], ot, ov), pd_kd=PDConfig().kd, joint_names=robot.JOINT_NAMES)
    for i in range(1, len(tr.gait)):
        if tr.gait[i] != tr.gait[i - 1]:
            out["switches"].append({"t": round(float(tr.gait_t[i]), 3), "from": list(tr.gait[i - 1]),
                                    "to": list(tr.gait[i])})
    out["overall"] = {"tracking_rmse": metrics.tracking_rmse(ov, cmd),
                      "cot": metrics.mean_cot(power_at_odom, robot.NOMINAL_MASS, ov),
                      "min_height": float(np.min(tr.odom_z)) if tr.odom_z else float("nan")}
    return out


def plot(tr: Trace, profile: VelocityProfile, t0: float, summary: dict, out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ot = np.array(tr.odom_t)
    colours = {"walk": "tab:green", "trot": "tab:blue", "gallop": "tab:red"}
    fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    ax[0].plot(ot, tr.odom_v, lw=0.8, color="k", label="measured v_x")
    ax[0].plot(ot, command_at(profile, ot, t0), lw=1.5, color="tab:orange", label="command")
    gt = list(tr.gait_t) + [ot[-1] if len(ot) else 0.0]
    for i, (g, _freq) in enumerate(tr.gait):
        ax[0].axvspan(gt[i], gt[i + 1], color=colours.get(g, "grey"), alpha=0.12, lw=0)
    ax[0].set_ylabel("forward speed (m/s)")
    ax[0].legend(loc="upper left")
    ax[0].set_title("FSM demo (shading: walk green, trot blue, gallop red)")
    jt = np.array(tr.js_t)
    if len(jt):
        power = metrics.joint_power(np.array(tr.js_qd), np.array(tr.js_tau))
        v = np.interp(jt, ot, tr.odom_v)
        ax[1].plot(jt, metrics.cost_of_transport(power, robot.NOMINAL_MASS, v), lw=0.5)
        ax[1].set_ylim(0, 3)
        ax[2].plot(jt, np.abs(np.array(tr.js_qd)).max(axis=1), lw=0.5)
    ax[1].set_ylabel("CoT")
    ax[2].set_ylabel("max |q_dot| (rad/s)")
    ax[2].set_xlabel("sim time (s)")
    fig.tight_layout()
    p = out_dir / "demo_trace.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return [p]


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


def main(argv=None) -> int:
    if argv is None:
        reexec_in_project_env()  # started by another venv's Python: this one's libraries first
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default="ramp")
    ap.add_argument("--policy-dir", default="")
    ap.add_argument("--out", default=str(REPO / "results" / "demo"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=900.0, help="wall-clock limit (s)")
    ap.add_argument("--record", default="", metavar="BAG", help="also record every topic to this new bag")
    StackConfig.add_foxglove_argument(ap)
    a = ap.parse_args(argv)
    policy_dir = a.policy_dir or default_policy_dir()
    try:
        load_policy_dir(policy_dir)
    except PolicyIncompatible as exc:
        print(f"demo: cannot start: {exc}", file=sys.stderr)
        return 2
    profile = VelocityProfile.load(a.profile)
    out_dir = Path(a.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    if a.record and Path(a.record).exists():
        print(f"demo: cannot start: {a.record} exists already (a bag is never overwritten)", file=sys.stderr)
        return 2
    cfg = StackConfig(mode="lockstep", selector="fsm", policy_dir=policy_dir, profile=a.profile, seed=a.seed,
                      wait_subscribers=3 if a.record else 2,  # the policy node, the collector, the recorder
                      foxglove=a.foxglove)
    stack = Stack(cfg, log_dir=str(out_dir / "logs"))
    recorder = start_recorder(a.record, stack.env, out_dir / "logs") if a.record else None
    atexit.register(stop_recorder, recorder, a.record)  # Ctrl-C too: the bag is closed readable
    if recorder is not None and recorder.poll() is not None:
        print(f"demo: the recorder exited at once; see {out_dir / 'logs' / 'record.log'}", file=sys.stderr)
        return 1
    # The collector joins the stack's private domain: rclpy reads it at init.
    os.environ["ROS_DOMAIN_ID"] = stack.env["ROS_DOMAIN_ID"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    trace = Trace()
    collector = Collector(trace)
    print(f"demo: lock-step stack on ROS_DOMAIN_ID={stack.env['ROS_DOMAIN_ID']}, profile {a.profile} "
          f"({profile.duration:.0f} s of sim time); logs in {out_dir / 'logs'}")
    t_wall = time.monotonic()
    t0 = None
    with stack:
        while time.monotonic() - t_wall < a.timeout:
            time.sleep(0.5)
            if t0 is None and trace.cmd_wall:
                t0 = 0.0  # a lock-step profile starts at sim time 0 (bring-up passes --start 0)
            dead = stack.dead()
            if any(n != "profile" for n in dead):
                print(f"demo: {dead} exited early; see {out_dir / 'logs'}", file=sys.stderr)
                collector.close()
                stop_recorder(recorder, a.record)
                return 1
            if t0 is not None and collector.last_t > t0 + profile.duration + 0.5:
                break
            if len(trace.odom_t) % 500 == 0 and trace.odom_t:
                print(f"  sim t = {collector.last_t:6.1f} s", flush=True)
        else:
            print("demo: wall-clock limit reached", file=sys.stderr)
    collector.close()
    stop_recorder(recorder, a.record)
    wall = time.monotonic() - t_wall
    if t0 is None:
        print("demo: the command profile never started", file=sys.stderr)
        return 1
    trace = trace.until(t0 + profile.duration + 0.5)
    summary = summarise(trace, profile, t0)
    summary["wall_time_s"] = round(wall, 1)
    summary["real_time_factor"] = round(summary["duration_s"] / wall, 2)
    plots = plot(trace, profile, t0, summary, out_dir)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    print(f"\nmultigait demo: {summary['duration_s']:.1f} s of sim time in {wall:.0f} s "
          f"(real-time factor {summary['real_time_factor']})")
    print(f"{'gait':8s} {'share':>6s} {'mean v':>7s} {'RMSE':>6s} {'CoT':>6s}")
    for g, s in summary["gaits"].items():
        if s["share"] > 0:
            print(f"{g:8s} {s['share']:6.2f} {s['mean_speed']:7.2f} {s['tracking_rmse']:6.3f} {s['cot']:6.2f}")
        else:
            print(f"{g:8s} {0.0:6.2f}       -      -      -")
    print("gait switches:")
    for sw in summary["switches"]:
        print(f"  t={sw['t']:6.2f} s  {sw['from'][0]} {sw['from'][1]} Hz -> {sw['to'][0]} {sw['to'][1]} Hz")
    print(f"overall tracking RMSE {summary['overall']['tracking_rmse']:.3f} m/s, CoT {summary['overall']['cot']:.2f}")
    print(f"wrote {out_dir / 'summary.json'} and {', '.join(str(p) for p in plots)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
