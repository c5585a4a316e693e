"""Section 4.2's evaluation as one command: Tables 6 and 7 and Figs. 5 to 9 under results/eval/.

    python -m multigait_control.evaluation.paper [--quick] [--columns trot_2.4 fsm ...] [--out results/eval]

Per column (evaluation.controllers: every single-gait policy at its two Table 6 frequencies,
the FSM of Table 5, the learned selector, EG, convex MPC) and per policy seed
(``policies/<gait>_seed2.pt``, see controllers), the protocol of evaluation.protocol:
the flat batch (the CoT sweep with command noise, which also gives Figs. 6-8 and the feasible
range, and the three RMSE trials), the TSR batch on the courses of evaluation.courses
(commands from that feasible range) and, for the columns that switch gaits, the safety batch.
Every batch is one batched MuJoCo rollout over both cores (``--nthread``, default 2).

Writes ``paper.json`` (every number, the seeds, the timings), ``table6.md``, ``table7.md``
and ``fig5_cot.png``, ``fig6_failure_rate.png``, ``fig7_tracking_rmse.png``,
``fig8_contact_error.png``, ``fig9_safety.png``. A column whose controller does not exist
yet (no selector.pt, no eg.pt, no MPC, no multigait env) is reported as not available. Table
7's "ours" is the selector, or the FSM (labelled) while there is no selector. ``--quick``:
tiny durations and counts (protocol.QUICK) for the tests; its numbers mean nothing, its
timings give the full run's estimate (printed). ``--merge`` keeps the columns of an earlier
paper.json in ``--out`` that this run does not run (a policy retrained, EG trained later).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from multigait_control.core.paths import REPO
from multigait_control.core.selection import DEFAULT_DECISION_FILTER, DecisionFilterConfig
from multigait_control.evaluation import columns as CL
from multigait_control.evaluation import paper_report as RP
from multigait_control.evaluation import protocol as P
from multigait_control.evaluation.controllers import Column

SEED = 2026
TASKS = ("flat", "tsr", "safety")


def run_column(col: Column, proto: P.Protocol, seed: int, nthread: int, tasks: tuple[str, ...] = TASKS,
               safety_span: tuple[float, float] | None = None) -> dict:
    """The ``tasks`` of one column and seed (of those it has); returns the run's record with
    per-task timings (wall s, env steps, envs) for the estimate. The safety batch's commands
    lie in ``safety_span`` (m/s: every switching column's, the union of the single gaits'
    feasible ranges) where it spans two Table 5 gaits (protocol.safety_range)."""
    run, timing = {"seed_label": col.seed_label, "seed": seed, **col.meta}, {}
    t = time.time()
    if "mpc" in col.tasks:
        run["flat"] = CL.run_mpc_flat(proto.rmse_speeds, proto.duration, proto.settle, seed, workers=nthread)
        run["timing"] = {"mpc": {"wall_s": round(time.time() - t, 2)}}
        return run
    run["flat"] = P.run_flat(col, proto, seed, nthread, desc=f"{col.key} {col.seed_label} flat")
    n = len(P.sweep_commands(col, proto.step)) + len(proto.rmse_speeds)
    timing["flat"] = {"wall_s": round(time.time() - t, 2), "env_steps": n * int(round(proto.duration / 0.02)),
                      "envs": n}
    if "tsr" in col.tasks and "tsr" in tasks:
        rng, source = P.tsr_range(col, run["flat"]["feasible_range"], proto)
        t = time.time()
        run["tsr"] = P.run_tsr(col, proto, seed, rng, nthread, desc=f"{col.key} {col.seed_label} tsr")
        run["tsr"]["command_source"] = source
        timing["tsr"] = {"wall_s": round(time.time() - t, 2), "env_steps": _tsr_steps(run["tsr"], proto),
                         "envs": 5 * proto.tsr_trials}
    if "safety" in col.tasks and "safety" in tasks:
        rng, source = P.safety_range(col, run["flat"]["feasible_range"], safety_span)
        t = time.time()
        run["safety"] = P.run_safety(col, proto, seed, rng, nthread, desc=f"{col.key} {col.seed_label} safety")
        run["safety"]["command_source"] = source
        timing["safety"] = {"wall_s": round(time.time() - t, 2),
                            "env_steps": proto.safety_envs * int(np.ceil((proto.safety_hold_s[1] * 3 +
                                                                          2 * proto.safety_window_s) / 0.02)),
                            "envs": proto.safety_envs}
    run["timing"] = timing
    return run


def _tsr_steps(tsr: dict, proto: P.Protocol) -> int:
    """Env steps the TSR batch took: every trial until the last one was decided."""
    ends = [v for c in tsr.values() if isinstance(c, dict) and "crossed_at_s" in c
            for v in (c["crossed_at_s"] + c["fell_at_s"]) if v is not None]
    trials = sum(len(c["command"]) for c in tsr.values() if isinstance(c, dict) and "command" in c)
    last = max(ends) if ends and len(ends) >= trials else proto.tsr_limit_s
    return trials * int(round(last / 0.02))


def cost_model(record: dict) -> tuple[float, float] | None:
    """(s per control step, s per env step) fitted by least squares to this run's batches
    (wall = steps x (a + b envs): a the per-step overhead, b the physics and inference per
    robot); None with fewer than two batches."""
    rows = [(tm["env_steps"] / tm["envs"], tm["env_steps"], tm["wall_s"])
            for c in record["columns"].values() for run in c.get("runs", [])
            for task, tm in run["timing"].items() if task != "mpc" and tm.get("envs")]
    if len(rows) < 2:
        return None
    x = np.array(rows)
    (a, b), *_ = np.linalg.lstsq(x[:, :2], x[:, 2], rcond=None)
    if a < 0 or b < 0:  # sizes too alike to separate the two: all of it per env step
        a, b = 0.0, float(np.sum(x[:, 2]) / np.sum(x[:, 1]))
    return float(a), float(b)


def estimate_full_s(record: dict, full: P.Protocol = P.Protocol()) -> float | None:
    """Seconds the full protocol would take for the columns of this run, at cost_model's rates
    (TSR counted to its time limit and the safety test at two batches: an upper bound)."""
    model = cost_model(record)
    if model is None:
        return None
    a, b = model
    total = 0.0
    for c in record["columns"].values():
        for run in c.get("runs", []):
            for task, tm in run["timing"].items():
                if task == "mpc":  # the 1 kHz core: wall time scales with the simulated time
                    total += tm["wall_s"] * full.duration / record["protocol"]["duration"]
                    continue
                steps, envs = {
                    "flat": (full.duration / 0.02, len(np.arange(*_sweep(c), full.step)) + len(full.rmse_speeds)),
                    "tsr": (full.tsr_limit_s / 0.02, 5 * full.tsr_trials),
                    "safety": (2 * (full.safety_hold_s[1] * 3 + 2 * full.safety_window_s) / 0.02, full.safety_envs),
                }[task]
                total += steps * (a + b * envs)
    return total


def _sweep(c: dict) -> tuple[float, float]:
    lo, hi = c.get("sweep") or (0.0, -1.0)
    return lo, hi + 1e-9


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny durations and counts (tests); numbers mean nothing")
    ap.add_argument("--columns", nargs="*", default=None,
                    help=f"column keys to run (default all): {' '.join(CL.ALL_KEYS)}")
    ap.add_argument("--out", default=str(REPO / "results" / "eval"))
    ap.add_argument("--policy-dir", default=str(REPO / "policies"))
    ap.add_argument("--seed", type=int, default=SEED, help="base seed; each column and policy seed offsets it")
    ap.add_argument("--nthread", type=int, default=2)
    ap.add_argument("--torch-threads", type=int, default=1,
                    help="torch threads for the policies' forward passes (default 1: the physics already "
                         "runs on --nthread threads; two torch threads beside them made each step 5x slower)")
    ap.add_argument("--merge", action="store_true",
                    help="keep the columns of OUT/paper.json that this run does not run (same protocol and seed)")
    ap.add_argument("--tasks", nargs="*", default=list(TASKS), choices=TASKS,
                    help="which tests to run (default all; the flat batch always runs: the others need its range)")
    ap.add_argument("--selector-filter", default=None, metavar="none|MARGIN:DWELL_S:SMOOTHING",
                    help="the learned selector's decision filter (core.selection.DecisionFilterConfig; default "
                         "the stack's, DEFAULT_DECISION_FILTER)")
    a = ap.parse_args(argv)
    threads = torch.get_num_threads()
    torch.set_num_threads(a.torch_threads)
    try:
        return run(a, ap)
    finally:
        torch.set_num_threads(threads)  # main() may run inside a test session


def run(a: argparse.Namespace, ap: argparse.ArgumentParser) -> int:
    proto = P.QUICK if a.quick else P.Protocol()
    try:
        decision_filter = (DEFAULT_DECISION_FILTER if a.selector_filter is None
                           else DecisionFilterConfig.parse(a.selector_filter))
    except ValueError as exc:
        ap.error(str(exc))
    cols = CL.all_columns(Path(a.policy_dir), decision_filter)
    if a.columns:
        unknown = set(a.columns) - set(CL.ALL_KEYS)
        if unknown:
            ap.error(f"unknown columns {sorted(unknown)}; choose from {CL.ALL_KEYS}")
        cols = [c for c in cols if c.key in a.columns]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    record = {"quick": a.quick, "seed": a.seed, "protocol": asdict(proto), "columns": {},
              "table7_ours": CL.table7_ours(cols)}
    if a.merge:
        record = merged_record(record, out / "paper.json", {c.key for c in cols}, ap)
    for col in cols:
        entry = record["columns"].setdefault(col.key, {"label": col.label, "available": col.available,
                                                       "reason": col.reason, "sweep": col.sweep, "runs": []})
        if not col.available:
            print(f"{col.key}: not available ({col.reason})")
            continue
        seed = a.seed + 1000 * CL.ALL_KEYS.index(col.key) + 100 * len(entry["runs"])
        t = time.time()
        # One command range for every switching column: over its own feasible range the FSM's
        # safety batch (0-0.84 m/s) met only walk <-> trot switches, the selector's (0-2.44) the
        # jumps from a walk to a gallop, where both fall (experiments.selector_safety_falls).
        entry["runs"].append(run_column(col, proto, seed, a.nthread, tuple(a.tasks), RP.union_span(record)))
        f = entry["runs"][-1]["flat"]
        print(f"{col.key} [{col.seed_label}] seed {seed}: feasible {f['feasible_range']}, CoT_avg "
              f"{_r(f['cot_avg'])} / {_r(f['cot_net_avg'])}, RMSE " +
              ", ".join(f"{v}: {_r(c['tracking_rmse'])}" for v, c in f["rmse"].items()) +
              (", TSR " + " ".join(f"{k} {v['tsr']:.2f}" for k, v in entry["runs"][-1]["tsr"].items()
                                   if isinstance(v, dict) and "tsr" in v) if "tsr" in entry["runs"][-1] else "") +
              f" ({time.time() - t:.0f} s)", flush=True)
    record["wall_time_s"] = round(time.time() - t0, 1) + sum(m["wall_time_s"] for m in record.get("merged", []))
    record["union_cot"] = RP.union_cot(record)
    est = estimate_full_s(record)
    record["cost_model_s"] = cost_model(record)
    record["estimated_full_s"] = None if est is None else round(est)
    (out / "paper.json").write_text(json.dumps(record, indent=1))
    (out / "table6.md").write_text(RP.table6(record))
    (out / "table7.md").write_text(RP.table7(record))
    figs = RP.figures(record, out)
    print(f"wrote {out / 'paper.json'}, table6.md, table7.md and {len(figs)} figures in {record['wall_time_s']} s")
    if est is not None:
        print(f"the full protocol for these columns at this run's rates ({record['cost_model_s'][0] * 1e3:.2f} ms per "
              f"step + {record['cost_model_s'][1] * 1e3:.3f} ms per robot step): about {est / 60:.0f} min"
              + (" (fitted to the quick mode's tiny batches, where the per-step overhead dominates: an upper "
                 "bound)" if a.quick else ""))
    return 0


def merged_record(record: dict, path: Path, running: set[str], ap: argparse.ArgumentParser) -> dict:
    """``--merge``: the columns of an earlier run's paper.json that this run does not run, kept
    (under the same protocol and base seed only); the columns run now replace theirs."""
    if not path.exists():
        return record
    old = json.loads(path.read_text())
    same = [old[k] == json.loads(json.dumps(record[k])) for k in ("protocol", "quick", "seed")]
    if not all(same):
        ap.error(f"--merge: {path} was run under another protocol, mode or seed; run all columns again")
    kept = {k: v for k, v in old["columns"].items() if k not in running}
    record["columns"].update(kept)
    # the wall time of this run is added to the earlier runs' (the record's wall_time_s: all of it)
    earlier = old.get("merged", []) + [{"columns": sorted(kept), "wall_time_s": old["wall_time_s"]
                                        - sum(m["wall_time_s"] for m in old.get("merged", []))}]
    record["merged"] = earlier
    if record["table7_ours"] == "fsm" and kept.get("selector", {}).get("available"):
        record["table7_ours"] = "selector"
    return record


def _r(x) -> str:
    return "n/a" if x is None else f"{x:.4f}"


if __name__ == "__main__":
    raise SystemExit(main())
