"""Which gait does a trained selector choose at each held command, and how sure is it?

The first selector almost never walks (a 2-4 % share over the ramp). This reads the exported
selector's own gait distribution: softmax of its logits and the arg-max share, per held
forward command, in its training environment on flat ground without randomisation, every
robot starting in Table 5's gait for its command (as the training episodes start), 10
selector steps of settling, then ``--steps`` steps measured.

    python -m experiments.selector_gait_probabilities policies/selector.pt --json out.json

Prints one line per command; ``--json`` writes the table.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from multigait_control.core.selector_observation import normalised_frequency
from multigait_control.training.selector_env import SelectorEnv, SelectorEnvConfig
from multigait_msgs_py.gait_table import GAIT_NAMES

COMMANDS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 0.9, 1.2, 1.5, 2.0, 2.5)


def held_env(commands: np.ndarray, seed: int) -> SelectorEnv:
    """A flat SelectorEnv whose every robot holds its own forward command for ever."""
    cfg = SelectorEnvConfig(num_envs=len(commands), nthread=1, curriculum=False, randomize=False,
                            projectile_rate=0.0, yaw_range=(0.0, 0.0), seed=seed)
    env = SelectorEnv(cfg)
    p = env.profile

    def hold(_ids=None):
        p.v0[:], p.v1[:], p.ramp[:], p.dur[:], p.yaw[:] = commands, commands, False, 1e9, 0.0

    p.reset = hold
    hold()
    env.vx[:] = commands  # the slewed command starts where it is held
    ids = np.arange(len(commands))
    env._start_decisions(ids)
    env._apply_command(ids)
    return env


def to_action(out: torch.Tensor) -> torch.Tensor:
    """The exported selector's output (N, 6: logits, frequency per gait) as the env's action (N, 2)."""
    g = out[:, :3].argmax(1)
    f = out[:, 3:].gather(1, g[:, None])[:, 0]
    u = normalised_frequency(g.numpy(), f.numpy())
    return torch.stack([g.float(), torch.as_tensor(u, dtype=torch.float32)], 1)


def measure(path: str, commands=COMMANDS, repeats: int = 4, steps: int = 30, seed: int = 1) -> list[dict]:
    cmd = np.repeat(np.asarray(commands, float), repeats)
    env = held_env(cmd, seed)
    selector = torch.jit.load(path)
    probs, chosen, n = np.zeros((len(cmd), 3)), np.zeros((len(cmd), 3)), 0
    obs = env.get_observations()
    for k in range(10 + steps):
        with torch.no_grad():
            out = selector(obs["policy"])
        obs, _, _, _ = env.step(to_action(out))
        if k >= 10:
            probs += torch.softmax(out[:, :3], 1).numpy()
            chosen += np.eye(3)[out[:, :3].argmax(1).numpy()]
            n += 1
    rows = []
    for i, v in enumerate(commands):
        s = slice(i * repeats, (i + 1) * repeats)
        rows.append({"command": v, "p": dict(zip(GAIT_NAMES, np.round(probs[s].mean(0) / n, 4).tolist())),
                     "argmax_share": dict(zip(GAIT_NAMES, np.round(chosen[s].mean(0) / n, 3).tolist()))})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("selector", help="an exported selector .pt")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=4)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    rows = measure(a.selector, repeats=a.repeats, steps=a.steps)
    for r in rows:
        print(f"{r['command']:4.1f} m/s  p " + " ".join(f"{g} {r['p'][g]:.3f}" for g in GAIT_NAMES)
              + "   arg-max " + " ".join(f"{g} {r['argmax_share'][g]:.2f}" for g in GAIT_NAMES))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"selector": a.selector, "steps": a.steps, "repeats": a.repeats, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
