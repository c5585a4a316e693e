"""Section 4.2's protocol on any Column (evaluation.controllers): one batched run per test.

    flat     the CoT sweep (every ``step`` m/s over the column's sweep, ``duration`` s each,
             Gaussian command noise of ``command_noise`` m/s drawn at every control step; Figs.
             5-8 and the feasible range) and the three RMSE trials (0.375, 0.9, 1.5 m/s, no
             noise; Table 6's RMSE rows, Table 7's CoT), in one batch on flat ground
    tsr      ``tsr_trials`` trials on each course of evaluation.courses, at a constant command
             drawn uniformly from the feasible range (from ``tsr_min_command`` up: slower
             than 10 m in 60 s cannot cross), until every trial has crossed or failed
    safety   robots whose command jumps to another Table 5 row every ``safety_hold_s`` s;
             every gait switch the controller makes with two windows of trace after it gives
             one joint-velocity ratio, until ``safety_switches`` are collected

Errors, contacts and CoT of the flat runs are taken after the first ``settle`` s; a step on
which a robot fell is not measured and the robot restarts in place with the same command.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from multigait_control.core.metrics import joint_velocity_ratio
from multigait_control.evaluation import courses as C
from multigait_control.evaluation.controllers import Column, RunSpec
from multigait_control.evaluation.feasibility import THRESHOLDS, feasible_range, range_mean
from multigait_control.evaluation.paper_metrics import JOINT_GROUPS, SweepStats, TrialTracker
from multigait_msgs_py.gait_table import FSM_TABLE

RMSE_SPEEDS = (0.375, 0.9, 1.5)


@dataclass(frozen=True)
class Protocol:
    """Durations (s), commands (m/s), counts. Defaults: section 4.2 as printed.

    Attributes:
        duration: length of each flat trial (s).
        settle: first seconds of a flat trial left out of its errors, contacts and CoT.
        step: sweep command spacing (m/s).
        command_noise: std of the Gaussian noise on the sweep's commands (m/s).
        rmse_speeds: the RMSE(dv_L), RMSE(dv_M), RMSE(dv_H) commands (m/s).
        tsr_trials: trials per course.
        tsr_limit_s: a trial that has not crossed by then failed (s).
        tsr_min_command: lowest TSR command (m/s): 10 m in 60 s needs 0.17 m/s.
        course: the courses.
        safety_switches: switches to collect.
        safety_envs: robots per safety batch.
        safety_hold_s: (min, max) time between two command jumps (s).
        safety_window_s: each of the ratio's two windows (s).
        safety_max_batches: give up collecting after this many batches.
    """

    duration: float = 40.0
    settle: float = 1.0
    step: float = 0.02
    command_noise: float = 0.1
    rmse_speeds: tuple[float, ...] = RMSE_SPEEDS
    tsr_trials: int = 20
    tsr_limit_s: float = 60.0
    tsr_min_command: float = 0.25
    course: C.CourseConfig = field(default_factory=C.CourseConfig)
    safety_switches: int = 2000
    safety_envs: int = 400
    safety_hold_s: tuple[float, float] = (3.0, 5.0)
    safety_window_s: float = 1.0
    safety_max_batches: int = 4


#: The quick mode (tests): every test exercised, tiny durations and counts.
QUICK = Protocol(duration=1.0, settle=0.2, step=1.0, tsr_trials=1, tsr_limit_s=1.0,
                 course=C.CourseConfig(length=0.5, start_pad=1.0, run_out=0.5, lane_width=2.0, resolution=0.025),
                 safety_switches=1, safety_envs=3, safety_hold_s=(0.5, 0.8), safety_window_s=0.2,
                 safety_max_batches=1)


def sweep_commands(column: Column, step: float) -> np.ndarray:
    if column.sweep is None:
        return np.zeros(0)
    lo, hi = column.sweep
    return np.round(np.arange(lo, hi + 1e-9, step), 4)


def _steps(rollout, seconds: float) -> int:
    return int(round(seconds / rollout.control_dt))


def run_flat(column: Column, proto: Protocol, seed: int, nthread: int = 2, desc: str = "") -> dict:
    """The sweep and the RMSE trials of one column in one batch; returns {"sweep": per-command
    lists, "rmse": {speed: cells}, "feasible_range", "cot_avg", "cot_net_avg", "seed"}."""
    sweep = sweep_commands(column, proto.step)
    cmds = np.concatenate([sweep, proto.rmse_speeds])
    noise = np.r_[np.full(len(sweep), proto.command_noise), np.zeros(len(proto.rmse_speeds))]
    rollout = column.build(RunSpec(cmds, seed, proto.duration, nthread=nthread))
    stats = SweepStats(len(cmds))
    rng = np.random.default_rng(seed + 1)
    skip = _steps(rollout, proto.settle)
    for k in tqdm(range(_steps(rollout, proto.duration)), desc=desc or f"{column.key} flat", leave=False):
        ev = rollout.step(cmds + noise * rng.normal(0.0, 1.0, len(cmds)))
        stats.update(ev, cmds, k >= skip)
    res = stats.result(proto.duration)
    m = len(sweep)
    out = {k: v[:m] for k, v in res.items()}
    out["command"] = sweep.tolist()
    thresholds = {k: v for k, v in THRESHOLDS.items() if out[k][0] is not None} if m else {}
    rng_ = feasible_range(out, thresholds) if m else None
    rmse = {str(v): {k: res[k][m + i] for k in res} for i, v in enumerate(proto.rmse_speeds)}
    return {"seed": seed, "sweep": out, "rmse": rmse, "feasible_range": rng_,
            "feasibility_criteria": sorted(thresholds),
            "cot_avg": range_mean(out, "cot", rng_), "cot_net_avg": range_mean(out, "cot_net", rng_)}


def tsr_range(column: Column, feasible: tuple[float, float] | None, proto: Protocol) -> tuple[tuple[float, float], str]:
    """The TSR commands' (low, high) m/s and where they come from: the feasible range from
    ``tsr_min_command`` up, or, without one, the column's sweep (labelled so)."""
    lo, hi, source = *(feasible or column.sweep), "feasible range" if feasible else "sweep (no feasible range)"
    lo = max(lo, proto.tsr_min_command)
    if hi < lo:
        return (hi, hi), source + f", all below {proto.tsr_min_command} m/s: its top"
    return (lo, hi), source


def run_tsr(column: Column, proto: Protocol, seed: int, command_range: tuple[float, float], nthread: int = 2,
            desc: str = "") -> dict:
    """``tsr_trials`` trials per course in one batch; returns {course: {"tsr", "command",
    "crossed_at_s", "fell_at_s", "left_lane"}, "seed", "command_range"}."""
    course = C.build_course(proto.course, seed)
    names = list(course.lane_y)
    rng = np.random.default_rng(seed + 2)
    lane = np.repeat(np.arange(len(names)), proto.tsr_trials)
    spawn = np.concatenate([course.spawn(name, rng, proto.tsr_trials) for name in names])
    cmds = rng.uniform(*command_range, len(lane))
    rollout = column.build(RunSpec(cmds, seed, proto.tsr_limit_s, terrain=course.terrain, spawn=spawn,
                                   nthread=nthread))
    tracker = TrialTracker(np.full(len(lane), proto.course.length), proto.tsr_limit_s)
    lane_y = np.array([course.lane_y[n] for n in names])[lane]
    left = np.zeros(len(lane), bool)
    hit = np.flatnonzero(lane == names.index("projectile")) if "projectile" in names else np.array([], int)
    every = _steps(rollout, proto.course.projectile_interval)
    mass = None
    for k in tqdm(range(_steps(rollout, proto.tsr_limit_s)), desc=desc or f"{column.key} tsr", leave=False):
        if mass is not None and len(hit) and k % every == 0:
            rollout.kick(hit, C.projectile_dv(rng, mass[hit], proto.course))
        ev = rollout.step(cmds)
        mass = ev["mass"]
        t = (k + 1) * rollout.control_dt
        open_ = ~tracker.decided
        left |= open_ & (np.abs(ev["pos"][:, 1] - lane_y) > proto.course.lane_width / 2)
        tracker.update(t, ev["pos"][:, 0], ev["fell"])
        if tracker.decided.all():
            break
    out = {"seed": seed, "command_range": list(command_range)}
    for i, name in enumerate(names):
        sel = lane == i
        out[name] = {"tsr": float(np.mean(tracker.success[sel])), "command": cmds[sel].round(4).tolist(),
                     "crossed_at_s": _nan_none(tracker.crossed_at[sel]), "fell_at_s": _nan_none(tracker.fell_at[sel]),
                     "left_lane": int(left[sel].sum())}
    return out


def _nan_none(x: np.ndarray) -> list:
    return [None if np.isnan(v) else round(float(v), 3) for v in x]


def _row(v: np.ndarray) -> np.ndarray:
    rows = np.array([b.low for b in FSM_TABLE])
    return np.clip(np.searchsorted(rows, v, side="right") - 1, 0, len(FSM_TABLE) - 1)


def jump_commands(rng: np.random.Generator, current: np.ndarray, command_range: tuple[float, float]) -> np.ndarray:
    """New forward commands (m/s) in ``command_range``, each in a Table 5 row of another gait
    than the row of ``current`` (where the range has one): every jump asks the FSM to switch."""
    out = rng.uniform(*command_range, len(current))
    gaits = np.array([b.gait for b in FSM_TABLE])
    for _ in range(20):
        same = gaits[_row(out)] == gaits[_row(current)]
        if not same.any():
            break
        out[same] = rng.uniform(*command_range, int(same.sum()))
    return out


def safety_range(column: Column, feasible: tuple[float, float] | None,
                 common: tuple[float, float] | None = None) -> tuple[tuple[float, float], str]:
    """The safety test's command range and where it comes from: ``common`` (every switching
    column's: the union of the single gaits' feasible ranges), else the column's own feasible
    range, the first that spans two Table 5 gaits (so a jump can ask for a switch); else the
    column's sweep."""
    def spans_two(rng):
        return rng is not None and FSM_TABLE[_row(np.array([rng[0]]))[0]].gait != \
            FSM_TABLE[_row(np.array([rng[1]]))[0]].gait

    if spans_two(common):
        return tuple(common), "the union of the single gaits' feasible ranges"
    if spans_two(feasible):
        return tuple(feasible), "the column's own feasible range"
    return column.sweep, "the column's sweep"


def run_safety(column: Column, proto: Protocol, seed: int, command_range: tuple[float, float], nthread: int = 2,
               desc: str = "") -> dict:
    """Joint-velocity ratios of ``safety_switches`` gait switches; returns {"ratio": all joints
    per switch, "ratio_<group>": per joint group (hip, thigh, calf), "switches", "falls_in_window",
    "typical": the trace (hip |q_dot| max over legs, rad/s) around the median switch, "seed"}."""
    ratios = {"all": [], **{g: [] for g in JOINT_GROUPS}}
    falls_in_window, typical = 0, None
    rng = np.random.default_rng(seed + 3)
    w_before = 0.5
    for b in range(proto.safety_max_batches):
        n = proto.safety_envs
        cmds = rng.uniform(*command_range, n)
        steps = int(np.ceil((proto.safety_hold_s[1] * 3 + 2 * proto.safety_window_s) / 0.02))
        rollout = column.build(RunSpec(cmds, seed + 100 * b, steps * 0.02, nthread=nthread))
        next_jump = np.round(rng.uniform(*proto.safety_hold_s, n) / rollout.control_dt).astype(int)
        qd = np.zeros((steps, n, 12), np.float32)
        gait = np.zeros((steps, n), int)
        fell = np.zeros((steps, n), bool)
        for k in tqdm(range(steps), desc=desc or f"{column.key} safety {b + 1}", leave=False):
            jump = k == next_jump
            if jump.any():
                cmds[jump] = jump_commands(rng, cmds[jump], command_range)
                next_jump[jump] += np.round(rng.uniform(*proto.safety_hold_s, int(jump.sum())) /
                                            rollout.control_dt).astype(int)
            ev = rollout.step(cmds)
            qd[k], gait[k], fell[k] = ev["joint_vel"], ev["gait"], ev["fell"]
        w = _steps(rollout, proto.safety_window_s)
        for e in range(n):
            for s in np.flatnonzero(np.diff(gait[:, e]) != 0) + 1:
                if s + 2 * w > steps:
                    continue
                if fell[s:s + 2 * w, e].any():
                    falls_in_window += 1
                    continue
                ratios["all"].append(joint_velocity_ratio(qd[:, e], s, rollout.control_dt, proto.safety_window_s))
                for g, j in JOINT_GROUPS.items():
                    ratios[g].append(joint_velocity_ratio(qd[:, e], s, rollout.control_dt, proto.safety_window_s, j))
                if typical is None or abs(ratios["all"][-1] - np.nanmedian(ratios["all"])) < typical[0]:
                    b0 = max(s - int(w_before / 0.02), 0)
                    typical = (abs(ratios["all"][-1] - np.nanmedian(ratios["all"])), {
                        "t_s": (np.arange(b0, s + 2 * w) - s) * rollout.control_dt,
                        "hip_abs_qd": np.abs(qd[b0:s + 2 * w, e][:, JOINT_GROUPS["hip"]]).max(axis=1),
                        "all_abs_qd": np.abs(qd[b0:s + 2 * w, e]).max(axis=1),
                        "gait": gait[b0:s + 2 * w, e]})
        if len(ratios["all"]) >= proto.safety_switches:
            break
    trace = None if typical is None else {k: np.round(np.asarray(v, float), 4).tolist() for k, v in typical[1].items()}
    return {"seed": seed, "switches": len(ratios["all"]), "falls_in_window": falls_in_window,
            "command_range": list(command_range),
            **{("ratio" if g == "all" else f"ratio_{g}"): [round(r, 4) for r in v] for g, v in ratios.items()},
            "typical": trace}
