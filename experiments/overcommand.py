"""Does a policy fall short of its command because its reward prefers it?

A policy that runs slower than it is told (the 0.8 Hz walk reaches 66-76 % of 0.1-0.3 m/s) is
either the best its reward allows, or short of that optimum. This probe tells the two apart
without training: each environment is rewarded for a true command v* but the policy is shown
k v* (k >= 1) in its observation, so a larger k makes it move faster than it chooses to. If
some k > 1 earns more reward per step against v* than k = 1, faster motion that the policy
can already produce pays more: training has not found its own optimum. If k = 1 earns the
most, the reward itself prefers the shortfall, and the per-term rewards say which terms pay
for it.

The policy runs in its training environment as ``experiments.training_power`` loads it (the
run's checkpoint, terrain levels, Table 2 randomisation and observation noise), or with
``--flat`` on flat ground without randomisation or noise, as the feasibility sweep runs it.
Rewards are in kernel units per control step (the sum of eq. 18's terms, before GaitEnv's
scaling by the control period); the reported speed is the mean body-frame forward speed.

    python -m experiments.overcommand walk --frequency 0.8 [--run-dir runs/walk]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from experiments import training_power
from multigait_control.core.observation import PROPRIO_DIM
from multigait_control.training.rewards import TERMS, reward_terms
from multigait_control.training.run_env import load_run

#: index of the forward-speed command inside the actor's observation (core.observation: the
#: command segment follows the proprioceptive state).
COMMAND_VX = PROPRIO_DIM
#: ``--flat``: flat ground, no randomisation, no projectiles, exact observations.
FLAT = ("env.randomize=false", "env.curriculum=false", "env.projectile_rate=0.0",
        *(f"env.obs.{f}=0.0" for f in ("noise_gravity", "noise_ang_vel", "noise_joint_pos", "noise_joint_vel")))


def assign(commands: list[float], scales: list[float], num_envs: int) -> tuple[np.ndarray, np.ndarray]:
    """Per environment, the true command (m/s) and the factor on the one shown, (num_envs,) each;
    the (command, factor) pairs are dealt out in turn so each gets num_envs // pairs or one more."""
    pairs = [(c, k) for c in commands for k in scales]
    if num_envs < len(pairs):
        raise ValueError(f"{len(pairs)} (command, factor) pairs need at least as many environments, not {num_envs}")
    idx = np.arange(num_envs) % len(pairs)
    return np.array([pairs[i][0] for i in idx]), np.array([pairs[i][1] for i in idx])


def summarise(true_cmd: np.ndarray, scale: np.ndarray, rec: dict[str, np.ndarray], fell: np.ndarray,
              seconds: float) -> list[dict]:
    """Per (command, factor): mean speed, its share of the command, reward per term and in all
    (per control step, kernel units, over the steps the environment was not falling), falls per s.

    ``rec`` holds per-step arrays (steps, num_envs): "vx" and one per term in TERMS; ``fell``
    (steps, num_envs) bool.
    """
    out = []
    ok = ~fell
    for c in np.unique(true_cmd):
        for k in np.unique(scale):
            sel = (true_cmd == c) & (scale == k)
            if not sel.any():
                continue
            mask = ok[:, sel]
            w = mask.sum()
            mean = lambda a, s=sel, m=mask, n=w: float((a[:, s] * m).sum() / max(n, 1))  # noqa: E731
            terms = {t: mean(rec[t]) for t in TERMS}
            vx = mean(rec["vx"])
            out.append({"command": float(c), "factor": float(k), "shown": float(c * k), "envs": int(sel.sum()),
                        "speed": vx, "speed_ratio": vx / c if c > 0 else None,
                        "reward": sum(terms.values()), "terms": terms,
                        "falls_per_s": float(fell[:, sel].sum() / (sel.sum() * seconds))})
    return out


def run(runner, true_cmd: np.ndarray, scale: np.ndarray, frequency: float, steps: int, warmup: int,
        stochastic: bool) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Step the runner's environment with the commands fixed (reward against ``true_cmd``, the
    policy shown ``true_cmd * scale``); per-step records after ``warmup`` as ``summarise`` reads them."""
    env, alg = runner.env, runner.alg
    policy = alg.get_policy()
    n = env.num_envs
    env.fixed_command = np.stack([true_cmd, np.zeros(n), np.zeros(n)], axis=1)
    env.fixed_frequency = np.full(n, frequency)
    env.reset_idx(np.arange(n), first=True)
    obs = env.get_observations()
    shown = torch.as_tensor(true_cmd * scale * env.cfg.obs.lin_vel_scale, dtype=torch.float32)
    rec: dict[str, list[np.ndarray]] = {k: [] for k in (*TERMS, "vx", "vy", "wz")}
    yaw_rate = env.qvel_cols.start + 5  # qvel[5], the yaw rate GaitEnv's velocity term reads, inside the state vector
    fell = []
    with torch.inference_mode():
        for t in range(steps):
            obs["policy"][:, COMMAND_VX] = shown  # the environment wrote the true command there
            obs, _, _, extras = env.step(alg.act(obs) if stochastic else policy(obs))
            if t < warmup:
                continue
            ev = extras["eval"]
            paid = reward_terms(ev["errors"], runner.env_cfg.reward)  # as GaitEnv paid them
            for k in TERMS:
                rec[k].append(np.asarray(paid[k], float).copy())
            rec["vx"].append(ev["lin_vel_b"][:, 0].copy())
            rec["vy"].append(ev["lin_vel_b"][:, 1].copy())
            rec["wz"].append(env.state[:, yaw_rate].copy())
            fell.append(ev["fell"].copy())
    return {k: np.asarray(v) for k, v in rec.items()}, np.asarray(fell)


def build_parser() -> argparse.ArgumentParser:
    """training_power's run command line (gait, --run-dir, --steps, --warmup, --json) and the probe's own."""
    ap = training_power.build_parser(__doc__)
    ap.set_defaults(steps=400, warmup=100)
    ap.add_argument("--frequency", type=float, required=True, help="gait frequency (Hz)")
    ap.add_argument("--commands", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.4, 0.5],
                    help="true forward commands (m/s), each > 0")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 1.15, 1.3, 1.5],
                    help="factors on the command shown to the policy")
    ap.add_argument("--flat", action="store_true",
                    help="flat ground, no randomisation, exact observations (as the feasibility sweep)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="change the run's config for this probe, e.g. env.reward.beta.velocity=40 to score "
                         "the same motion under another reward (the policy is unchanged)")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    a, run_dir = training_power.parse_run_args(argv, ap=ap)
    if min(a.commands) <= 0 or min(a.factors) <= 0:
        ap.error("commands and factors must be positive")
    overrides = list(a.set)
    if a.flat:
        overrides = [*FLAT, *overrides]
    with load_run(a.gait, run_dir, overrides) as (runner, record):
        true_cmd, scale = assign(a.commands, a.factors, runner.env.num_envs)
        report = {"gait": a.gait, "run_dir": str(run_dir), "iteration": record["iterations"],
                  "frequency": a.frequency, "flat": a.flat, "set": a.set, "steps": a.steps, "warmup": a.warmup}
        seconds = (a.steps - a.warmup) * runner.env.cfg.control_dt
        for mode in ("deterministic", "stochastic"):
            rec, fell = run(runner, true_cmd, scale, a.frequency, a.steps, a.warmup, mode == "stochastic")
            report[mode] = summarise(true_cmd, scale, rec, fell, seconds)
    print(f"{a.gait} at iteration {report['iteration']} ({run_dir}), {a.frequency:g} Hz, "
          f"{'flat, exact observations' if a.flat else 'training environment'}: reward per control step "
          f"against the true command, the policy shown factor x command")
    for mode in ("deterministic", "stochastic"):
        print(f"  {mode}")
        print("    cmd  factor  speed  ratio  reward | " + " ".join(f"{t[:8]:>8s}" for t in TERMS) + " | falls/s")
        for r in report[mode]:
            ratio = "  -  " if r["speed_ratio"] is None else f"{r['speed_ratio']:5.2f}"
            print(f"    {r['command']:4.2f} {r['factor']:5.2f}  {r['speed']:6.3f}  {ratio}  {r['reward']:6.3f} | "
                  + " ".join(f"{r['terms'][t]:8.3f}" for t in TERMS) + f" | {r['falls_per_s']:.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
