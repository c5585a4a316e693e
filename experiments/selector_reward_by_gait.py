"""Which decision does the selector's reward prefer at each speed?

The selector's short runs settled on the trot at every speed (train_selector.yaml's header).
Before touching a weight, this measures the reward each *fixed* decision earns in the
selector's own environment: for every command and every (gait, frequency) at the ends of its
range, the mean of each weighted term of training.selector_rewards over held commands. If the
walk's total is below the trot's at low speed, the weights (not PPO) make the trot optimal.

    python -m experiments.selector_reward_by_gait --commands 0.2 0.4 0.8 1.5 2.2 --steps 40

Prints one line per command and decision; ``--json`` writes the table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np
import torch

from multigait_control.core.selector_observation import frequency_of
from multigait_control.training import selector_rewards as SR
from multigait_control.training.selector_env import SelectorEnv, SelectorEnvConfig
from multigait_msgs_py.gait_table import GAIT_NAMES

DECISIONS = [(g, u) for g in range(len(GAIT_NAMES)) for u in (-1.0, 1.0)]


def measure(command: float, args, bank=None) -> tuple[list[dict], object]:
    """Mean weighted terms (per selector step) for every decision at one held command."""
    rows = []
    for gait, u in DECISIONS:
        cfg = SelectorEnvConfig(num_envs=args.envs, nthread=1, vx_range=(command, command), yaw_range=(0.0, 0.0),
                                segment_probs=(1.0, 0.0, 0.0), curriculum=args.terrain, randomize=args.randomize,
                                projectile_rate=0.0, seed=args.seed)
        if args.cot_weight is not None:
            w = {**cfg.reward.weights, "cot": args.cot_weight}
            cfg = dataclasses.replace(cfg, reward=SR.SelectorRewardConfig(weights=w))
        env = SelectorEnv(cfg, bank=bank)
        bank = env.bank
        act = torch.tensor([[float(gait), u]] * args.envs)
        sums, n, falls, err, cot = {t: 0.0 for t in SR.TERMS}, 0, 0.0, 0.0, 0.0
        for k in range(args.warmup + args.steps):
            _, reward, _, extras = env.step(act)
            if k < args.warmup:
                continue
            for t in SR.TERMS:
                sums[t] += extras["log"][f"/selector_reward/{t}"]
            falls += extras["log"]["/selector/fall_rate"]
            err += extras["log"]["/selector/speed_error"]
            cot += extras["log"]["/selector/cot"]
            n += 1
        freq = float(frequency_of(np.array([gait]), np.array([u]))[0])  # env 0 may have just restarted
        row = {"command": command, "gait": GAIT_NAMES[gait], "frequency": freq,
               **{t: sums[t] / n for t in SR.TERMS}, "total": sum(sums.values()) / n,
               "fall_rate": falls / n, "speed_error": err / n, "cot_value": cot / n}
        rows.append(row)
        print(f"{command:4.2f} m/s {row['gait']:6s} {freq:3.1f} Hz  total {row['total']:+.3f}  "
              + "  ".join(f"{t} {row[t]:+.3f}" for t in SR.TERMS)
              + f"  | err {row['speed_error']:.3f} CoT {row['cot_value']:.2f} falls {row['fall_rate']:.3f}", flush=True)
    return rows, bank


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--commands", type=float, nargs="+", default=[0.2, 0.4, 0.8, 1.5, 2.2])
    p.add_argument("--steps", type=int, default=40, help="selector steps measured (0.2 s each)")
    p.add_argument("--warmup", type=int, default=10, help="selector steps skipped first")
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--terrain", action="store_true", help="the Table 3 curriculum (default: flat)")
    p.add_argument("--randomize", action="store_true", help="Table 2's randomisation (default: off)")
    p.add_argument("--cot-weight", type=float, default=None, help="override the cot term's weight")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json", default="")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    rows, bank = [], None
    for c in args.commands:
        r, bank = measure(c, args, bank)
        rows += r
        best = max(r, key=lambda x: x["total"])
        print(f"  best at {c:.2f} m/s: {best['gait']} {best['frequency']:.1f} Hz", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
