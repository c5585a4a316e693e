"""Which gait a policy runs: its footfall pattern at held commands (for EG, whose gaits emerge).

    python -m multigait_control.evaluation.footfalls eg --speeds 0.375 0.9 1.5 --out results/eg_gaits.json

Per command, on flat ground without command noise: each foot's duty factor (share of control
steps in contact) and the phase of its touchdowns relative to the front-right foot's, in strides
(0 to 1), from the mean stride period of the FR foot; the gait is named from the phases
(``classify``). Any column of evaluation.columns works (a single-gait column shows its own
schedule: trot_2.4 reads "trot").
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from multigait_control.core.gait_fidelity import debounce, rising_edges
from multigait_control.core.paths import REPO
from multigait_control.evaluation import columns as CL
from multigait_control.evaluation.controllers import RunSpec

FEET = ("FR", "FL", "RR", "RL")
#: Contact runs shorter than this many 20 ms control steps are merged into their neighbours (a
#: foot grazing the ground mid-swing, or lifting for one step mid-stance, would read as a stride).
MIN_RUN_STEPS = 3


def touchdowns(contact: np.ndarray) -> list[np.ndarray]:
    """Per foot, the step indices where contact (T, 4) bool goes from off to on."""
    c = np.asarray(contact, bool)
    return [rising_edges(c[:, i]) for i in range(c.shape[1])]


def relative_phases(contact: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(stride period of FR in steps, phase (4,) of each foot's touchdowns after FR's in strides
    (FR 0), strides (4,) of each foot per FR stride). NaN where a foot has under two touchdowns
    (standing, or never lifting)."""
    td = touchdowns(contact)
    if len(td[0]) < 2:
        return float("nan"), np.full(4, np.nan), np.full(4, np.nan)
    period = float(np.median(np.diff(td[0])))
    phases, rate = np.zeros(4), np.ones(4)
    for i in range(1, 4):
        if len(td[i]) < 2:
            phases[i] = rate[i] = np.nan
            continue
        rate[i] = period / float(np.median(np.diff(td[i])))
        # each of the foot's touchdowns against the FR touchdown before it, averaged on the circle
        prev = np.searchsorted(td[0], td[i], side="right") - 1
        ok = prev >= 0
        lag = (td[i][ok] - td[0][prev[ok]]) / period
        angle = np.angle(np.mean(np.exp(2j * np.pi * lag)))
        phases[i] = float(np.mod(angle / (2 * np.pi), 1.0))
    return period, phases, rate


def classify(phases: np.ndarray, duty: np.ndarray, rate: np.ndarray | None = None, tol: float = 0.15) -> str:
    """A gait's name from the touchdown phases (FR, FL, RR, RL; strides after FR), the duty
    factors and each foot's strides per FR stride (``rate``, default all 1).

    Feet that do not all step at FR's rate (within 15 %) make an "irregular" gait. Otherwise
    pairs within ``tol`` of a stride land together: trot (FR with RL, FL with RR, the pairs apart),
    pace (FR with RR), bound (FR with FL, RR with RL), pronk (all four); four feet apart are a
    "walk" with a duty factor above 0.7, else a "gallop" (four beats); "stand": no stride."""
    if np.isnan(phases).any():
        return "stand" if np.nanmean(duty) > 0.9 else "irregular"
    if rate is not None and np.any(np.abs(np.asarray(rate) - 1.0) > 0.15):
        return "irregular"

    def together(a: float, b: float) -> bool:
        d = abs(a - b) % 1.0
        return min(d, 1.0 - d) < tol

    fr, fl, rr, rl = 0.0, *phases[1:]
    if together(fr, fl) and together(fr, rr) and together(fr, rl):
        return "pronk"
    if together(fr, rl) and together(fl, rr) and not together(fr, fl):
        return "trot"
    if together(fr, rr) and together(fl, rl) and not together(fr, fl):
        return "pace"
    if together(fr, fl) and together(rr, rl) and not together(fr, rr):
        return "bound"
    return "walk" if np.mean(duty) > 0.7 else "gallop"


def measure(column, speeds: list[float], duration: float = 10.0, settle: float = 2.0, seed: int = 1,
            nthread: int = 1) -> list[dict]:
    """Footfalls of ``column`` (evaluation.columns.Column) at each held forward command (m/s)."""
    cmds = np.asarray(speeds, float)
    rollout = column.build(RunSpec(cmds, seed, duration + settle, nthread=nthread))
    n = int(round((duration + settle) / rollout.control_dt))
    skip = int(round(settle / rollout.control_dt))
    contact, speed, fell = [], [], np.zeros(len(cmds), bool)
    for k in range(n):
        ev = rollout.step(cmds)
        fell |= np.asarray(ev["fell"], bool)
        if k >= skip:
            contact.append(np.asarray(ev["contact"], bool))
            speed.append(ev["lin_vel_b"][:, 0])
    contact = np.stack(contact)  # (T, N, 4)
    out = []
    for j, v in enumerate(cmds):
        c = debounce(contact[:, j], MIN_RUN_STEPS)
        period, phases, rate = relative_phases(c)
        duty = c.mean(0)
        hz = None if np.isnan(period) else 1.0 / (period * rollout.control_dt)
        out.append({"command": float(v), "mean_speed": float(np.mean(np.asarray(speed)[:, j])),
                    "fell": bool(fell[j]), "frequency_hz": hz,
                    "duty": dict(zip(FEET, duty.round(3).tolist())),
                    "phase": dict(zip(FEET, [None if np.isnan(p) else round(float(p), 3) for p in phases])),
                    "strides_per_fr_stride": dict(zip(FEET, [None if np.isnan(x) else round(float(x), 2)
                                                             for x in rate])),
                    "gait": classify(phases, duty, rate)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("column", help=f"a column key: {' '.join(CL.ALL_KEYS)}")
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.375, 0.9, 1.5])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--policy-dir", default=str(REPO / "policies"))
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    cols = [c for c in CL.all_columns(Path(a.policy_dir)) if c.key == a.column]
    if not cols:
        ap.error(f"unknown column {a.column}; choose from {CL.ALL_KEYS}")
    if not cols[0].available:
        ap.error(f"{a.column} is not available: {cols[0].reason}")
    rows = measure(cols[0], a.speeds, a.duration)
    for r in rows:
        duty = " ".join(f"{f} {d:.2f}" for f, d in r["duty"].items())
        print(f"{r['command']:.3f} m/s: {r['gait']:9s} speed {r['mean_speed']:.2f} m/s, "
              f"{r['frequency_hz'] or float('nan'):.2f} Hz, duty {duty}"
              + ", phase " + " ".join(f"{f} {p}" for f, p in r["phase"].items()) + (" (fell)" if r["fell"] else ""))
    if a.out:
        Path(a.out).write_text(json.dumps({"column": a.column, "duration_s": a.duration, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
