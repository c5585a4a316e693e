"""What happens before the falls that follow a gait switch in the switching-safety batch?

``evaluation.paper``'s safety batch (``evaluation.protocol.run_safety``) counts 18 switches of the
committed selector (decision filter 0:1:0.3) followed within 2 s by a fall, against 0 for the FSM,
and says no more. This runs the same batch (the same robots, commands, jumps and seeds) and,
for every fall, reports what led to it: the last command jump before it (from, to, m/s, and how
long before the fall), the gait and frequency in force at the jump and at the fall, the gait
switches between the two, and the speed the robot ran at the fall.

    python -m experiments.selector_safety_falls [--column selector|fsm] [--filter 0:1:0.3] --json out.json
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np

from multigait_control.core.paths import policy_dir
from multigait_control.core.selection import DEFAULT_DECISION_FILTER, DecisionFilterConfig
from multigait_control.evaluation import columns as C
from multigait_control.evaluation.controllers import RunSpec
from multigait_control.evaluation.protocol import Protocol, jump_commands
from multigait_msgs_py.gait_table import GAIT_NAMES


def trace_falls(cmd: np.ndarray, gait: np.ndarray, freq: np.ndarray, speed: np.ndarray, fell: np.ndarray,
                dt: float) -> list[dict]:
    """One record per fall from per-step logs (steps, robots): forward command (m/s), gait index,
    frequency (Hz), forward speed (m/s), fell; dt the control period (s)."""
    out = []
    for e in range(cmd.shape[1]):
        for k in np.flatnonzero(fell[:, e]):
            jumps = np.flatnonzero(np.diff(cmd[: k + 1, e]) != 0) + 1
            j = int(jumps[-1]) if len(jumps) else 0
            before = max(j - 1, 0)
            switches = np.flatnonzero(np.diff(gait[j: k + 1, e]) != 0) + j + 1
            out.append({
                "robot": e, "t_s": round(k * dt, 2),
                "jump_from": round(float(cmd[j - 1, e]), 3) if j else None, "jump_to": round(float(cmd[j, e]), 3),
                "since_jump_s": round((k - j) * dt, 2),
                "gait_at_jump": f"{GAIT_NAMES[gait[before, e]]} {freq[before, e]:.2f}",
                "gait_at_fall": f"{GAIT_NAMES[gait[k, e]]} {freq[k, e]:.2f}",
                "switches_since_jump": [[round(float((s - j) * dt), 2), GAIT_NAMES[gait[s - 1, e]],
                                         GAIT_NAMES[gait[s, e]]] for s in switches],
                "speed_at_fall": round(float(np.mean(speed[max(k - 10, 0): k + 1, e])), 3)})
    return out


def run(column, proto: Protocol, seed: int, batches: int, nthread: int,
        command_range: tuple[float, float]) -> list[dict]:
    """The safety batch of run_safety (same random streams), recording each robot's command,
    gait, frequency, speed and falls at every control step; one record per fall."""
    rng = np.random.default_rng(seed + 3)
    falls = []
    for b in range(batches):
        n = proto.safety_envs
        cmds = rng.uniform(*command_range, n)
        steps = int(np.ceil((proto.safety_hold_s[1] * 3 + 2 * proto.safety_window_s) / 0.02))
        rollout = column.build(RunSpec(cmds, seed + 100 * b, steps * 0.02, nthread=nthread))
        dt = rollout.control_dt
        next_jump = np.round(rng.uniform(*proto.safety_hold_s, n) / dt).astype(int)
        cmd_log = np.zeros((steps, n))
        gait = np.zeros((steps, n), int)
        freq = np.zeros((steps, n))
        speed = np.zeros((steps, n))
        fell = np.zeros((steps, n), bool)
        for k in range(steps):
            jump = k == next_jump
            if jump.any():
                cmds[jump] = jump_commands(rng, cmds[jump], command_range)
                next_jump[jump] += np.round(rng.uniform(*proto.safety_hold_s, int(jump.sum())) / dt).astype(int)
            ev = rollout.step(cmds)
            cmd_log[k], gait[k], fell[k] = cmds, ev["gait"], ev["fell"]
            freq[k] = [c.frequency for c in rollout.current]
            speed[k] = ev["lin_vel_b"][:, 0]
        falls += [dict(f, batch=b) for f in trace_falls(cmd_log, gait, freq, speed, fell, dt)]
    return falls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--column", choices=("selector", "fsm"), default="selector")
    ap.add_argument("--filter", default=DEFAULT_DECISION_FILTER.label, help="the selector's decision filter")
    ap.add_argument("--policy-dir", type=Path, default=policy_dir())
    ap.add_argument("--selector", type=Path, default=None, help="selector file (default <policy-dir>/selector.pt)")
    ap.add_argument("--seed", type=int, default=9026,
                    help="the safety run's seed (results/eval/paper.json: the selector's, 9026)")
    ap.add_argument("--range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                    help="command range (m/s; default the selector's in results/eval/paper.json, 0-2.44)")
    ap.add_argument("--batches", type=int, default=1)
    ap.add_argument("--nthread", type=int, default=1)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    column = C.selector_column(a.policy_dir, DecisionFilterConfig.parse(a.filter), path=a.selector) \
        if a.column == "selector" else C.fsm_column(a.policy_dir)
    if not column.available:
        raise SystemExit(f"column {a.column} not available: {column.reason}")
    command_range = tuple(a.range) if a.range else (0.0, 2.44)
    print(f"commands {command_range[0]:.2f}-{command_range[1]:.2f} m/s, seed {a.seed}, {a.batches} batch(es)")
    falls = run(column, Protocol(), a.seed, a.batches, a.nthread, command_range)
    print(f"{a.column} ({a.filter}): {len(falls)} falls in {a.batches} batch(es) of {Protocol().safety_envs} robots")
    for f in falls:
        start = "start" if f["jump_from"] is None else f"{f['jump_from']:.2f}"
        print(f"  t {f['t_s']:5.2f}  jump {start} -> {f['jump_to']:.2f} m/s {f['since_jump_s']:.2f} s "
              f"before; {f['gait_at_jump']} -> {f['gait_at_fall']}; switches {f['switches_since_jump']}; "
              f"ran {f['speed_at_fall']:.2f} m/s")
    print("gait at the fall:", dict(Counter(f["gait_at_fall"].split()[0] for f in falls)))
    if a.json:
        a.json.write_text(json.dumps({"column": a.column, "selector": str(a.selector or ""), "filter": a.filter,
                                      "seed": a.seed, "batches": a.batches, "command_range": command_range,
                                      "falls": falls}, indent=1))


if __name__ == "__main__":
    main()
