"""Step responses from standstill over a policy's whole feasible range (issue 8, item 6).

    python -m multigait_control.evaluation.step_response walk --json results/step_response/walk.json

For each of the gait's two evaluation frequencies (Table 4) and each command on a ``--step``
grid inside the feasible range that ``results/feasibility_<gait>.json`` found (the paper's
three criteria) and from ``--min`` (0.1 m/s) up: the policy on the ROS-free 1 kHz core
(evaluation.power.run_policy, its trained joint dynamics, the policy runner's start ramp
included) stands, then gets the command as a step at t = 0 and runs ``--seconds``. Reported per
command: t90, the first time the speed averaged over 0.5 s reaches 90 % of the command
(evaluation.power.rise_time; inf: never), the mean speed after ``HOLD_FROM_S`` and its share of
the command, and whether it fell. Item 6 asks for t90 <= 3 s at every such command.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from multigait_control.core.paths import REPO, policy_file
from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.evaluation.power import rise_time, run_policy
from multigait_msgs_py.gait_table import GAITS

#: Item 6's bound on t90 (s).
T90_MAX_S = 3.0
#: The hold is measured from here (s): 2.4 strides of the slowest gait (0.8 Hz) after the step.
HOLD_FROM_S = 3.0


def commands_in(feasible: tuple[float, float] | None, lo: float, step: float) -> list[float]:
    """The commands (m/s) on the ``step`` grid inside the range ``feasible`` and not below ``lo``;
    none for no range."""
    if feasible is None:
        return []
    first = math.ceil(max(lo, feasible[0]) / step - 1e-9)
    last = math.floor(feasible[1] / step + 1e-9)
    return [round(i * step, 6) for i in range(first, last + 1)]


def respond(policy, gait: str, frequency: float, speed: float, seconds: float) -> dict:
    """One step response: {"command", "t90_s" (None for never), "held", "held_ratio", "fell"}."""
    run = run_policy(policy, gait, frequency, speed, seconds, trained_joint_dynamics(policy.metadata))
    t90 = rise_time(run["t"], run["v"], speed)
    held = float(run["v"][run["t"] > HOLD_FROM_S].mean())
    return {"command": speed, "t90_s": None if math.isinf(t90) else round(t90, 3), "held": round(held, 4),
            "held_ratio": round(held / speed, 4), "fell": bool(run["fell"])}


def missed(rows: list[dict]) -> list[float]:
    """The commands of ``rows`` (respond's results) whose t90 exceeds T90_MAX_S, or that fell."""
    return [r["command"] for r in rows if r["fell"] or r["t90_s"] is None or r["t90_s"] > T90_MAX_S]


def shown(path: Path | str) -> str:
    """``path`` relative to the repository where it lies inside it (a JSON that travels with it)."""
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=sorted(GAITS))
    ap.add_argument("--policy", default="", help="policy file (default policies/<gait>.pt)")
    ap.add_argument("--feasibility", default="", help="its sweep (default results/feasibility_<gait>.json)")
    ap.add_argument("--min", type=float, default=0.1, help="lowest command (m/s)")
    ap.add_argument("--step", type=float, default=0.1, help="command spacing (m/s)")
    ap.add_argument("--seconds", type=float, default=8.0, help="sim time per response (s)")
    ap.add_argument("--json", default="")
    a = ap.parse_args(argv)
    if a.step <= 0 or a.min <= 0 or a.seconds <= HOLD_FROM_S + 1.0:
        ap.error(f"--step and --min must be > 0 and --seconds > {HOLD_FROM_S + 1.0:g}")
    sweep_path = Path(a.feasibility or REPO / "results" / f"feasibility_{a.gait}.json")
    if not sweep_path.exists():
        ap.error(f"no feasibility sweep {sweep_path}: run evaluation.feasibility {a.gait} first")
    sweep = json.loads(sweep_path.read_text())
    path = a.policy or str(policy_file(a.gait))
    policy = load_policy(path, gait=a.gait)
    out = {"gait": a.gait, "policy": shown(path), "feasibility": shown(sweep_path), "seconds": a.seconds,
           "t90_max_s": T90_MAX_S, "hold_from_s": HOLD_FROM_S, "frequencies": {}}
    for key, s in sweep["summary"].items():
        rng = s["feasible_range"]
        rows = [respond(policy, a.gait, float(key), c, a.seconds) for c in commands_in(rng, a.min, a.step)]
        late = missed(rows)
        out["frequencies"][key] = {"feasible_range": rng, "responses": rows, "missed": late}
        print(f"{a.gait} {key} Hz, feasible {rng}: t90 over 3 s or a fall at {late or 'no command'}")
        for r in rows:
            t90 = "never" if r["t90_s"] is None else f"{r['t90_s']:.2f} s"
            print(f"  {r['command']:4.2f} m/s  t90 {t90:>7s}  held {r['held']:.3f} m/s ({r['held_ratio']:.2f})"
                  f"{'  FELL' if r['fell'] else ''}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
