"""Where each reward kernel sits in training: per term, the errors the policy produces and how
much gradient the kernel gives there.

Every term is F(x) = alpha exp(-beta x^2) (eq. 18). Its slope |dF/dx| = 2 alpha beta x
exp(-beta x^2) is steepest at x* = 1/sqrt(2 beta) and falls off on both sides. Beyond about
3 x* the kernel pays nearly nothing whatever the error (under 6 % of its steepest slope): the
term is saturated, and PPO sees no reason to reduce the error there. Far below x* the term
is already at its maximum. Loads a run's checkpoint into its training environment (as
``experiments.training_power``) and steps it with the sampled actions PPO trains on and the
deterministic ones an evaluation runs.

    python -m experiments.reward_kernels gallop [--run-dir runs/gallop] [--steps 200]
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from experiments.training_power import kernel_slope, parse_run_args
from multigait_control.training.rewards import TERMS, kernel, reward_terms
from multigait_control.training.run_env import load_run, stepped

#: x / x* beyond which a kernel counts as saturated: its slope there is under 3 e^-4 = 5.5 % of the steepest.
SATURATED = 3.0


def relative_slope(x: np.ndarray, beta: float) -> np.ndarray:
    """|dF/dx| at x over its maximum (at x* = 1/sqrt(2 beta)): (|x| / x*) exp(1/2 - beta x^2); alpha cancels."""
    x_star = 1.0 / np.sqrt(2.0 * beta)
    return kernel_slope(np.abs(x), 1.0, beta) / kernel_slope(x_star, 1.0, beta)


def term_report(errors: np.ndarray, alpha: float, beta: float, reward: np.ndarray | None = None) -> dict:
    """One term's summary over the errors x (flat array, the term's units); ``reward`` the
    term's reward for the same samples where it is not the bare kernel (the gated energy
    term), else alpha exp(-beta x^2)."""
    x_star = 1.0 / np.sqrt(2.0 * beta)
    rel = relative_slope(errors, beta)
    if reward is None:
        reward = kernel(errors, alpha, beta)
    return {"alpha": alpha, "beta": beta, "x_star": float(x_star),
            "x_p10": float(np.percentile(errors, 10)), "x_p50": float(np.median(errors)),
            "x_p90": float(np.percentile(errors, 90)),
            "reward_mean": float(np.mean(reward)),
            "relative_slope_mean": float(np.mean(rel)),
            "saturated_share": float(np.mean(errors > SATURATED * x_star))}


def collect(runner, steps: int, warmup: int, stochastic: bool) -> dict[str, np.ndarray]:
    """Per term, the raw errors of every env and step after ``warmup``; flat arrays."""
    rec: dict[str, list[np.ndarray]] = {k: [] for k in TERMS}
    for _, e in stepped(runner, steps, warmup, stochastic):
        for k in TERMS:
            rec[k].append(np.asarray(e["errors"][k], float).copy())
    return {k: np.concatenate(v) for k, v in rec.items()}


def main(argv: list[str] | None = None) -> int:
    a, run_dir = parse_run_args(argv, __doc__)
    with load_run(a.gait, run_dir) as (runner, record):
        rw = runner.env_cfg.reward
        report = {"gait": a.gait, "run_dir": str(run_dir), "iteration": record["iterations"]}
        for mode in ("stochastic", "deterministic"):
            data = collect(runner, a.steps, a.warmup, mode == "stochastic")
            paid = reward_terms(data, rw)  # as GaitEnv pays them, the energy gate included
            report[mode] = {k: term_report(data[k], rw.alpha[k], rw.beta[k], paid[k]) for k in TERMS}
            # The slope columns are the bare kernel's; a gated energy term is paid less (reward_mean).
            report[mode]["energy"]["tracking_gate"] = rw.energy_tracking_gate
    print(f"{a.gait} at iteration {report['iteration']} ({run_dir}): errors x in each term's units, "
          f"x* = 1/sqrt(2 beta) where the kernel is steepest; saturated: x > {SATURATED:g} x*")
    for mode in ("stochastic", "deterministic"):
        print(f"  {mode}")
        for k, r in report[mode].items():
            print(f"    {k:12s} alpha {r['alpha']:5.2f} reward {r['reward_mean']:5.3f}  x p10/50/90 "
                  f"{r['x_p10']:8.3f} {r['x_p50']:8.3f} {r['x_p90']:8.3f}  x* {r['x_star']:8.3f}  "
                  f"slope {100 * r['relative_slope_mean']:3.0f} % of steepest  "
                  f"saturated {100 * r['saturated_share']:3.0f} %")
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
