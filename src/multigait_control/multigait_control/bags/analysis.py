"""The gait-transition analysis of ``analyze``: run data from a bag, transitions, segments, report and plots."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from multigait_control.bags.reader import Bag, map_to_sim, sim_time_reference
from multigait_control.bags.types import NS, STAMP_KEY, BagError
from multigait_control.core import metrics
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import CodecError, decode_gait_command
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.dynamics import JointDynamics
from multigait_sim.pd import PDConfig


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
    Both use multigait_control.core.metrics, the definitions every evaluation shares.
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
                                               joint.frictionloss, PDConfig().kd, joint_names=robot.JOINT_NAMES)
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
