"""Where the energy goes in training: the per-step CoT that the energy reward sees.

Loads a run's checkpoint into its training environment (full setup: terrain curriculum at
the checkpoint's levels, Table 2 randomisation) and steps it twice, with the sampled
actions PPO trains on and with the deterministic ones an evaluation runs, and prints per
command-speed bin: mean joint power (W), the PD law's own damping kd q_dot^2 (W), the
per-step CoT (eq. 15 over one 20 ms step, as ``GaitEnv`` rewards it) and the slope of the
energy kernel alpha exp(-beta CoT^2) there, against the kernel's steepest slope.

    python -m experiments.training_power trot [--run-dir runs/trot] [--steps 200]

A kernel whose slope is small where the per-step CoT of training lies gives the policy
little reason to save energy, whatever its weight.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from multigait_control.core import metrics
from multigait_control.core.paths import REPO
from multigait_control.training.run_env import load_run, stepped
from multigait_msgs_py.gait_table import GAIT_NAMES

#: command-speed bins (m/s) of the report
BINS = ((0.0, 0.1), (0.1, 0.3), (0.3, 0.6), (0.6, 0.9), (0.9, 1.2), (1.2, 1.6), (1.6, 2.5))


def kernel_slope(cot: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """|d/dx alpha exp(-beta x^2)| at x = cot: 2 alpha beta x exp(-beta x^2)."""
    return 2.0 * alpha * beta * cot * np.exp(-beta * np.square(cot))


def collect(runner, steps: int, warmup: int, stochastic: bool) -> dict[str, np.ndarray]:
    """Per env and step after ``warmup``: command and measured speed (m/s), joint power and
    kd q_dot^2 (W), per-step CoT; flat arrays of (steps - warmup) * num_envs."""
    rec: dict[str, list[np.ndarray]] = {"vx_cmd": [], "vx": [], "power": [], "pd_damping": [], "cot": []}
    for env, e in stepped(runner, steps, warmup, stochastic):
        speed = np.linalg.norm(e["lin_vel_b"][:, :2], axis=1)
        rec["vx_cmd"].append(env.command[:, 0].copy())
        rec["vx"].append(e["lin_vel_b"][:, 0].copy())
        rec["power"].append(e["power"])
        rec["pd_damping"].append(e["power_terms"]["pd_damping"])
        rec["cot"].append(metrics.cost_of_transport(e["power"], e["mass"], speed))
    return {k: np.concatenate(v) for k, v in rec.items()}


def summarise(data: dict[str, np.ndarray], alpha: float, beta: float) -> dict:
    """Overall and per-bin means, CoT percentiles and the kernel's mean slope."""
    slope = kernel_slope(data["cot"], alpha, beta)

    def stats(sel: np.ndarray) -> dict:
        c = data["cot"][sel]
        return {"n": int(sel.sum()), "vx": float(data["vx"][sel].mean()), "power_w": float(data["power"][sel].mean()),
                "pd_damping_w": float(data["pd_damping"][sel].mean()), "cot_mean": float(c.mean()),
                "cot_p10": float(np.percentile(c, 10)), "cot_p50": float(np.median(c)),
                "cot_p90": float(np.percentile(c, 90)), "kernel_slope": float(slope[sel].mean())}

    out = {"all": stats(np.ones_like(data["cot"], dtype=bool)), "bins": {}}
    for lo, hi in BINS:
        sel = (data["vx_cmd"] >= lo) & (data["vx_cmd"] < hi)
        if sel.sum() >= 50:
            out["bins"][f"{lo:.1f}-{hi:.1f}"] = stats(sel)
    return out


def build_parser(description: str = __doc__) -> argparse.ArgumentParser:
    """The command line of a report over a run in its training environment (this module's and
    experiments.reward_kernels')."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=GAIT_NAMES)
    ap.add_argument("--run-dir", help="run with latest.pt and record.json (default: runs/<gait>)")
    ap.add_argument("--steps", type=int, default=200, help="control steps per mode (20 ms each)")
    ap.add_argument("--warmup", type=int, default=50, help="steps left out at the start of each mode")
    ap.add_argument("--json", help="write the report here")
    return ap


def parse_run_args(argv: list[str] | None, description: str = __doc__,
                   ap: argparse.ArgumentParser | None = None) -> tuple[argparse.Namespace, Path]:
    """build_parser's arguments (or those of ``ap``, a build_parser extended by the caller),
    checked, and the run directory they name."""
    ap = ap or build_parser(description)
    a = ap.parse_args(argv)
    if a.steps <= a.warmup:
        ap.error(f"--steps ({a.steps}) must exceed --warmup ({a.warmup})")
    return a, Path(a.run_dir or REPO / "runs" / a.gait)


def main(argv: list[str] | None = None) -> int:
    a, run_dir = parse_run_args(argv)
    with load_run(a.gait, run_dir) as (runner, record):
        alpha, beta = runner.env_cfg.reward.alpha["energy"], runner.env_cfg.reward.beta["energy"]
        peak = kernel_slope(np.array([1.0 / np.sqrt(2.0 * beta)]), alpha, beta)[0]
        report = {"gait": a.gait, "run_dir": str(run_dir), "iteration": record["iterations"], "alpha": alpha,
                  "beta": beta, "kernel_peak_slope": float(peak), "kernel_peak_at_cot": float(1 / np.sqrt(2 * beta))}
        for mode in ("stochastic", "deterministic"):
            report[mode] = summarise(collect(runner, a.steps, a.warmup, mode == "stochastic"), alpha, beta)
    print(f"{a.gait} at iteration {report['iteration']}: energy kernel alpha {alpha:g}, beta {beta:g}, steepest "
          f"slope {peak:.3f} at CoT {report['kernel_peak_at_cot']:.2f}")
    for mode in ("stochastic", "deterministic"):
        s = report[mode]["all"]
        print(f"  {mode:13s} all: P {s['power_w']:6.1f} W (kd q_dot^2 {s['pd_damping_w']:5.1f} W), per-step CoT mean "
              f"{s['cot_mean']:.2f} median {s['cot_p50']:.2f}, kernel slope {s['kernel_slope']:.3f}")
        for name, b in report[mode]["bins"].items():
            cot = f"{b['cot_p10']:.2f}/{b['cot_p50']:.2f}/{b['cot_p90']:.2f}"
            print(f"    cmd {name:>7s} m/s  v {b['vx']:5.2f}  P {b['power_w']:6.1f} W  kd {b['pd_damping_w']:5.1f} W  "
                  f"CoT p10/50/90 {cot}  slope {b['kernel_slope']:.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
