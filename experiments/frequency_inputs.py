"""Does the actor know the gait frequency? How much of it each part of its input explains.

The policy sees the phase signal (eqs. 6 to 9) but not the frequency itself, unless trained with
``env.obs.frequency_input``. Steps a run's checkpoint in its training environment (frequencies
drawn over its ``freq_range``, sampled actions, as PPO collects) and fits an MLP
(critic_inputs.fit_r2: trained on three quarters of the environments, R^2 on the rest) to each
environment's gait frequency from:

* the policy group (proprioception, command, phase, last action);
* the policy group and the history (the whole observation);
* what the actor's MLP sees: the estimator's z and v_hat, and the normalised policy group;
* z and v_hat alone.

    python -m experiments.frequency_inputs walk [--run-dir runs/walk] --json out.json

If the whole observation explains the frequency but the actor's MLP input does not, the
estimator drops what tells one frequency from another, and the actor can fit its stride to the
frequency only as far as its MLP input holds it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from experiments import training_power
from experiments.critic_inputs import fit_r2
from multigait_control.training.run_env import load_run
from multigait_msgs_py.gait_table import THETA_PERIOD


def record(runner, steps: int, warmup: int) -> dict[str, np.ndarray]:
    """(T, N, ...) arrays over ``steps`` sampled-action steps after ``warmup``: the policy group,
    the history, the actor's MLP input and the gait frequency (Hz) of each environment."""
    env, alg = runner.env, runner.alg
    actor = alg.get_policy()
    rec: dict[str, list[np.ndarray]] = {k: [] for k in ("policy", "history", "latent", "frequency")}
    obs = env.get_observations()
    with torch.inference_mode():
        for t in range(warmup + steps):
            if t >= warmup:
                rec["policy"].append(obs["policy"].numpy().copy())
                rec["history"].append(obs["history"].numpy().copy())
                rec["latent"].append(actor.get_latent(obs).numpy().copy())
                rec["frequency"].append(1.0 / env.theta[:, THETA_PERIOD])
            obs, _, _, _ = env.step(alg.act(obs))
    return {k: np.stack(v) for k, v in rec.items()}


def main(argv: list[str] | None = None) -> int:
    ap = training_power.build_parser(__doc__)
    ap.set_defaults(steps=250, warmup=50)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="change the run's config")
    a, run_dir = training_power.parse_run_args(argv, ap=ap)
    with load_run(a.gait, run_dir, a.set) as (runner, rec_json):
        data = record(runner, a.steps - a.warmup, a.warmup)
    zv = data["latent"].shape[-1] - data["policy"].shape[-1]  # z and v_hat come before the policy group
    f, valid = data["frequency"], np.ones(data["frequency"].shape, bool)
    inputs = {"policy group": data["policy"],
              "policy group + history": np.concatenate([data["policy"], data["history"]], -1),
              "actor MLP input (z, v_hat, policy group)": data["latent"],
              "z, v_hat": data["latent"][..., :zv]}
    report = {"gait": a.gait, "run_dir": str(run_dir), "iteration": rec_json["iterations"], "set": a.set,
              "steps": a.steps, "warmup": a.warmup, "fits": {}}
    for name, X in inputs.items():
        fit = report["fits"][name] = fit_r2(X, f, valid, iterations=2000)
        print(f"frequency from {name:42s} ({X.shape[-1]:3d}): R^2 {fit['r2']:.3f}, residual {fit['residual_rms']:.3f}"
              f" Hz of std {fit['return_std']:.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
