"""What the demo reports from its trace: the summary (per gait, per switch, overall) and its PNGs.

ROS-free: it works on the demo's ``Trace`` (lists on sim time), so tests can feed it made-up
traces. Every CoT is given in both of the paper's readings (DESIGN.md): ``cot`` the summed
absolute joint powers (the text's, the stricter), ``cot_net`` |q_dot^T tau| (eqs. 15 and 24 as
printed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from multigait_control.core import metrics
from multigait_control.core.profiles import VelocityProfile
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.pd import PDConfig

COLOURS = {"walk": "tab:green", "trot": "tab:blue", "gallop": "tab:red"}
#: Switches drawn in the switch figure (Fig. 9b-c), the first ones of the run.
MAX_SWITCH_PANELS = 6


def command_at(profile: VelocityProfile, t: np.ndarray, t0: float) -> np.ndarray:
    """The profile's forward command (m/s) at sim times ``t`` (s), the profile started at ``t0``."""
    return np.array([profile.command(max(x - t0, 0.0))[0] for x in t])


def gait_at(tr, t: np.ndarray) -> list[tuple[str, float]]:
    """The (gait, frequency Hz) in force at each sim time of ``t``, from /gait_command."""
    gt = np.array(tr.gait_t)
    if not len(gt):
        return [("none", 0.0)] * len(t)
    return [tr.gait[max(int(np.searchsorted(gt, x, side="right")) - 1, 0)] for x in t]


def _powers(tr) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(joint-state times (s), summed absolute power (W), |q_dot^T tau| (W)) per /joint_states."""
    jt = np.array(tr.js_t)
    if not len(jt):
        return jt, np.zeros(0), np.zeros(0)
    qd, tau = np.array(tr.js_qd), np.array(tr.js_tau)
    return jt, metrics.joint_power(qd, tau), metrics.joint_power_terms(qd, tau)["net_abs"]


def switches(tr) -> list[dict]:
    """Each gait switch: sim time (s), from and to (gait, Hz), and section 4.2.4's joint-velocity
    ratio (max |q_dot| in the second after the switch over that in the next; None when the run
    ends sooner)."""
    jt = np.array(tr.js_t)
    dt = float(np.median(np.diff(jt))) if len(jt) > 1 else 0.0
    out = []
    for i in range(1, len(tr.gait)):
        if tr.gait[i] == tr.gait[i - 1]:
            continue
        t = float(tr.gait_t[i])
        ratio = float("nan")
        if dt > 0:
            ratio = metrics.joint_velocity_ratio(np.array(tr.js_qd), int(np.searchsorted(jt, t)), dt)
        out.append({"t": round(t, 3), "from": list(tr.gait[i - 1]), "to": list(tr.gait[i]),
                    "joint_velocity_ratio": round(ratio, 3) if np.isfinite(ratio) else None})
    return out


def stride_cot(tr) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoT (summed absolute powers) averaged over each stride of the gait in force: (stride
    start times (s), stride end times (s), CoT), consecutive strides of 1 / frequency s each."""
    ot, ov = np.array(tr.odom_t), np.array(tr.odom_v)
    jt, p_abs, _ = _powers(tr)
    if len(ot) < 2 or not len(jt):
        return np.zeros(0), np.zeros(0), np.zeros(0)
    starts, ends, cots = [], [], []
    t = float(ot[0])
    while t < ot[-1]:
        freq = gait_at(tr, np.array([t]))[0][1] or 1.0
        t1 = t + 1.0 / freq
        js = (jt >= t) & (jt < t1)
        os_ = (ot >= t) & (ot < t1)
        if js.any() and os_.any():
            starts.append(t)
            ends.append(min(t1, float(ot[-1])))
            cots.append(metrics.mean_cot(p_abs[js], robot.NOMINAL_MASS, ov[os_]))
        t = t1
    return np.array(starts), np.array(ends), np.array(cots)


#: A zero command counts towards the standstill figure from this long (s) after it began: the
#: runner's stand_after_s (0.3) and its fade (0.5), and the stance settling.
STILL_SETTLE_S = 1.5


def standstill(t: np.ndarray, v: np.ndarray, cmd: np.ndarray, settle: float = STILL_SETTLE_S) -> dict:
    """Mean |forward speed| (m/s) over the samples whose command has been zero for ``settle`` s
    (times ``t`` s, speeds ``v`` and commands ``cmd`` m/s, all (N,)); its duration (s)."""
    t, v, cmd = (np.asarray(x, float) for x in (t, v, cmd))
    last_moving = np.maximum.accumulate(np.where(np.abs(cmd) > 0.02, t, -np.inf)) if len(t) else t
    sel = (np.abs(cmd) <= 0.02) & (t - last_moving >= settle)
    if len(t) and np.isinf(last_moving[0]):  # still from the start: settled from t[0] + settle
        sel &= t - t[0] >= settle
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return {"duration_s": round(float(sel.sum() * dt), 2),
            "mean_abs_speed": round(float(np.mean(np.abs(v[sel]))), 4) if sel.any() else None}


def summarise(tr, profile: VelocityProfile, t0: float) -> dict:
    """Per gait: share of time, mean speed and command, tracking RMSE, CoT (both readings) and
    the power breakdown; the gait switches with their joint-velocity ratios; overall figures."""
    ot, ov = np.array(tr.odom_t), np.array(tr.odom_v)
    cmd = command_at(profile, ot, t0)
    names = np.array([g[0] for g in gait_at(tr, ot)])
    jt, p_abs, p_net = _powers(tr)
    abs_at, net_at = (np.interp(ot, jt, p_abs), np.interp(ot, jt, p_net)) if len(jt) else (0 * ot, 0 * ot)
    out = {"duration_s": float(ot[-1] - ot[0]) if len(ot) > 1 else 0.0, "gaits": {}}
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
            "cot": metrics.mean_cot(abs_at[sel], robot.NOMINAL_MASS, ov[sel]),
            "cot_net": metrics.mean_cot(net_at[sel], robot.NOMINAL_MASS, ov[sel]),
        }
        js_sel = np.isin(np.searchsorted(ot, jt).clip(0, len(ot) - 1), np.flatnonzero(sel))
        if js_sel.sum() >= 2:
            # The sim's default joint dynamics: the demo starts the sim without joint parameters.
            out["gaits"][g]["power"] = metrics.power_breakdown(
                np.array(tr.js_qd)[js_sel], np.array(tr.js_tau)[js_sel], robot.NOMINAL_MASS,
                np.interp(jt[js_sel], ot, ov), pd_kd=PDConfig().kd, joint_names=robot.JOINT_NAMES)
    out["switches"] = switches(tr)
    out["standstill"] = standstill(ot, ov, cmd)
    ratios = [s["joint_velocity_ratio"] for s in out["switches"] if s["joint_velocity_ratio"] is not None]
    out["overall"] = {"tracking_rmse": metrics.tracking_rmse(ov, cmd),
                      "cot": metrics.mean_cot(abs_at, robot.NOMINAL_MASS, ov),
                      "cot_net": metrics.mean_cot(net_at, robot.NOMINAL_MASS, ov),
                      "median_joint_velocity_ratio": float(np.median(ratios)) if ratios else None,
                      "min_height": float(np.min(tr.odom_z)) if tr.odom_z else float("nan")}
    return out


def print_summary(summary: dict, selector: str) -> None:
    print(f"\nmultigait demo ({selector} selector): {summary['duration_s']:.1f} s of sim time in "
          f"{summary.get('wall_time_s', float('nan')):.0f} s (real-time factor {summary.get('real_time_factor')})")
    print(f"{'gait':8s} {'share':>6s} {'mean v':>7s} {'RMSE':>6s} {'CoT':>6s} {'CoT net':>8s}")
    for g, s in summary["gaits"].items():
        if s["share"] > 0:
            print(f"{g:8s} {s['share']:6.2f} {s['mean_speed']:7.2f} {s['tracking_rmse']:6.3f} {s['cot']:6.2f} "
                  f"{s['cot_net']:8.2f}")
        else:
            print(f"{g:8s} {0.0:6.2f}       -      -      -        -")
    print("gait switches (joint-velocity ratio: max |q_dot| in the second after over the next second):")
    within = [abs(sw["to"][1] - sw["from"][1]) for sw in summary["switches"] if sw["to"][0] == sw["from"][0]]
    for sw in summary["switches"]:
        if sw["to"][0] == sw["from"][0]:
            continue  # a frequency change within a gait: counted below (summary.json lists each)
        r = sw["joint_velocity_ratio"]
        print(f"  t={sw['t']:6.2f} s  {sw['from'][0]} {sw['from'][1]} Hz -> {sw['to'][0]} {sw['to'][1]} Hz"
              f"  ratio {'-' if r is None else f'{r:.2f}'}")
    if within:
        print(f"  and {len(within)} frequency changes within a gait (mean |delta f| {np.mean(within):.3f} Hz, "
              f"largest {max(within):.3f} Hz; each in summary.json)")
    st = summary.get("standstill", {})
    if st.get("mean_abs_speed") is not None:
        print(f"at a zero command ({st['duration_s']:.1f} s, from {STILL_SETTLE_S} s after it began): "
              f"mean |v| {st['mean_abs_speed']:.3f} m/s")
    o = summary["overall"]
    print(f"overall tracking RMSE {o['tracking_rmse']:.3f} m/s, CoT {o['cot']:.2f} (summed |joint power|), "
          f"{o['cot_net']:.2f} (|q_dot^T tau|, eq. 24 as printed)")


def plot(tr, profile: VelocityProfile, t0: float, summary: dict, out_dir: Path, selector: str) -> list[Path]:
    """demo_trace.png (speed and command with the gait shaded, the gait frequency, CoT per stride)
    and demo_switches.png (joint velocities around each switch, as Fig. 9b-c)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ot = np.array(tr.odom_t)
    fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    ax[0].plot(ot, tr.odom_v, lw=0.8, color="k", label="measured v_x")
    ax[0].plot(ot, command_at(profile, ot, t0), lw=1.5, color="tab:orange", label="command")
    gt = list(tr.gait_t) + [ot[-1] if len(ot) else 0.0]
    for i, (g, _freq) in enumerate(tr.gait):
        ax[0].axvspan(gt[i], gt[i + 1], color=COLOURS.get(g, "grey"), alpha=0.12, lw=0)
    ax[0].set_ylabel("forward speed (m/s)")
    ax[0].legend(loc="upper left")
    ax[0].set_title(f"{selector} selector (shading: walk green, trot blue, gallop red)")
    if tr.gait:
        ax[1].step(list(tr.gait_t) + [gt[-1]], [f for _, f in tr.gait] + [tr.gait[-1][1]], where="post", color="k")
    ax[1].set_ylabel("gait frequency (Hz)")
    s0, s1, cot = stride_cot(tr)
    if len(cot):
        ax[2].hlines(cot, s0, s1, color="tab:purple", lw=2)
        ax[2].set_ylim(0, max(1.0, float(np.percentile(cot, 98)) * 1.2))
    ax[2].set_ylabel("CoT per stride\n(summed |joint power|)")
    ax[2].set_xlabel("sim time (s)")
    fig.tight_layout()
    paths = [out_dir / "demo_trace.png"]
    fig.savefig(paths[0], dpi=110)
    plt.close(fig)

    shown = summary["switches"][:MAX_SWITCH_PANELS]
    if shown and len(tr.js_t):
        jt, qd = np.array(tr.js_t), np.abs(np.array(tr.js_qd))
        fig, axes = plt.subplots(len(shown), 1, figsize=(9, 2.2 * len(shown)), squeeze=False)
        for a, sw in zip(axes[:, 0], shown, strict=True):
            sel = (jt >= sw["t"] - 1.0) & (jt <= sw["t"] + 2.0)
            a.plot(jt[sel] - sw["t"], qd[sel], lw=0.5, alpha=0.6)
            a.axvline(0.0, color="k", lw=1)
            a.axvspan(0.0, 1.0, color="tab:orange", alpha=0.1, lw=0)
            r = sw["joint_velocity_ratio"]
            a.set_title(f"{sw['from'][0]} {sw['from'][1]} Hz -> {sw['to'][0]} {sw['to'][1]} Hz at {sw['t']:.1f} s, "
                        f"ratio {'-' if r is None else f'{r:.2f}'}", fontsize=9)
            a.set_ylabel("|q_dot| (rad/s)")
        axes[-1, 0].set_xlabel("time from the switch (s); shaded: the ratio's first second")
        fig.tight_layout()
        paths.append(out_dir / "demo_switches.png")
        fig.savefig(paths[-1], dpi=100)
        plt.close(fig)
    return paths
