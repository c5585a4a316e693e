"""What does walking at low speed earn under the selector's own training profile?

The committed selector never walks (experiments.selector_gait_probabilities), although a
held command below 0.4 m/s earns the most per step with the walk
(experiments.selector_reward_by_gait). Held commands are not what the selector trains on:
its commands ramp and step every 2-6 s over 0-3 m/s, on the curriculum's terrain, with
Table 2's randomisation. This runs the training environment of ``config/train_selector.yaml``
(its robots on the checkpoint's curriculum tiles) under three policies, each from the same
seed, and reports the mean of every weighted reward term per selector step:

- ``selector``: the exported selector, arg-max gait and its mean frequency;
- ``selector+walk``: the same, except that whenever the command the selector sees is below
  ``--below`` m/s it walks, at the frequency its own walk head gives;
- ``selector+dither``: below ``--below`` the walk with probability ``--dither`` at each step,
  drawn afresh (as an untrained selector explores), else the selector's decision; its low
  steps are also scored by the gait drawn, over that step and the next (a switch's cross-fade
  outlasts one step), to show what one walking step earns amid trotting ones;
- ``fsm``: Table 5's FSM on the noiseless command (training.selector_warmstart.fsm_actions).

Every gait switch is also counted by its from and to gait, with whether the robot fell within
``--window`` selector steps of it.

If ``selector+walk`` earns more than ``selector``, walking is worth finding and PPO did not
find it; if less, the reward under this profile prefers the trot. Terms are also split by
whether the noiseless command was below ``--below`` (the low steps) or not, so that the cost
of the switches out of the walk shows where it falls.

    python -m experiments.selector_decision_returns policies/selector.pt --checkpoint runs/selector/latest.pt
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch
import yaml

from experiments.selector_gait_probabilities import to_action
from multigait_control.core.paths import config_dir
from multigait_control.core.selector_observation import normalised_frequency
from multigait_control.training import selector_rewards as SR
from multigait_control.training.selector_env import SelectorEnv, config_from_dict
from multigait_control.training.selector_warmstart import fsm_actions
from multigait_msgs_py.gait_table import GAIT_NAMES

ARMS = ("selector", "selector+walk", "selector+dither", "fsm")
WALK = GAIT_NAMES.index("walk")


def make_env(args) -> SelectorEnv:
    with open(config_dir() / "train_selector.yaml") as f:
        cfg = yaml.safe_load(f)
    env_cfg = dict(cfg["env"], nthread=1, num_envs=args.envs)
    if args.command_accel is not None:
        env_cfg["command_accel"] = args.command_accel
    if args.flat:
        env_cfg.update(curriculum=False, randomize=False)
    env = SelectorEnv(config_from_dict(env_cfg, seed=args.seed))
    if args.checkpoint and not args.flat:
        state = torch.load(args.checkpoint, weights_only=False)["curriculum"]
        env.load_curriculum_state({k: (v[:args.envs] if isinstance(v, list) else v) for k, v in state.items()})
        env.reset_idx(np.arange(args.envs), first=True)  # to the tiles, no promotion
    return env


def decide(arm: str, selector, env: SelectorEnv, obs, below: float, dither: float,
           rng: np.random.Generator) -> torch.Tensor:
    if arm == "fsm":
        return torch.as_tensor(fsm_actions(env.base_command[:, 0]), dtype=torch.float32)
    with torch.no_grad():
        out = selector(obs["policy"])
    act = to_action(out)
    if arm in ("selector+walk", "selector+dither"):
        low = env.env.command[:, 0] < below
        if arm == "selector+dither":
            low &= rng.random(len(low)) < dither
        low = torch.as_tensor(low)
        walk_u = torch.as_tensor(normalised_frequency(np.full(len(out), WALK), out[:, 3 + WALK].numpy()),
                                 dtype=torch.float32)
        act[low, 0] = float(WALK)
        act[low, 1] = walk_u[low]
    return act


def run_arm(arm: str, args, selector) -> dict:
    env = make_env(args)
    obs = env.get_observations()
    acc = {part: {t: 0.0 for t in (*SR.TERMS, "total")} | {"n": 0} for part in ("all", "low", "high")}
    share = np.zeros(3)
    rng = np.random.default_rng(args.seed)
    two_step = {g: [0.0, 0] for g in GAIT_NAMES}  # low steps by the gait drawn: r_t + r_t+1, count
    pending = None
    prev_gait = None
    switches = {}  # (from, to) -> [count, fell within the window]
    open_switches: list[tuple[int, int, int, int]] = []  # env, from, to, step
    for step in range(args.steps):
        low = env.base_command[:, 0] < args.below  # the command this step runs under, noiseless
        act = decide(arm, selector, env, obs, args.below, args.dither, rng)
        obs, reward, done, extras = env.step(act)
        m = extras["selector"]
        r = reward.numpy()
        if pending is not None:
            ids, gaits, r0, ended = pending
            r1 = np.where(ended, 0.0, r[ids])  # after an episode's end, r_t+1 is the next episode's
            for g, a, b in zip(gaits, r0, r1):
                two_step[GAIT_NAMES[g]][0] += float(a + b)
                two_step[GAIT_NAMES[g]][1] += 1
        ids = np.flatnonzero(low)
        pending = (ids, m["gait"][ids], r[ids], done.numpy()[ids])
        fell = m["falls"] > 0
        still_open = []
        for e, a, b, t0 in open_switches:
            if fell[e]:
                switches[(a, b)][1] += 1
            elif step - t0 < args.window:
                still_open.append((e, a, b, t0))
        open_switches = still_open
        if prev_gait is not None:
            for e in np.flatnonzero((m["gait"] != prev_gait) & (prev_gait >= 0)):
                key = (GAIT_NAMES[prev_gait[e]], GAIT_NAMES[m["gait"][e]])
                switches.setdefault(key, [0, 0])[0] += 1
                if fell[e]:
                    switches[key][1] += 1
                else:
                    open_switches.append((int(e), *key, step))
        prev_gait = np.where(done.numpy(), -1, m["gait"])  # a fresh episode's first decision is no switch
        terms = SR.reward_terms(m, env.cfg.reward)
        share += np.bincount(m["gait"], minlength=3)
        for part, mask in (("all", np.ones_like(low)), ("low", low), ("high", ~low)):
            a = acc[part]
            for t in SR.TERMS:
                a[t] += float(terms[t][mask].sum())
            a["total"] += float(r[mask].sum())
            a["n"] += int(mask.sum())
    out = {part: {k: (v / max(a["n"], 1) if k != "n" else v) for k, v in a.items()} for part, a in acc.items()}
    out["share"] = dict(zip(GAIT_NAMES, (share / share.sum()).round(3).tolist()))
    out["switches"] = {f"{a}->{b}": {"count": c, "fell_within_window": f}
                       for (a, b), (c, f) in sorted(switches.items())}
    out["low_two_step_by_gait"] = {g: {"mean": v[0] / v[1], "n": v[1]} for g, v in two_step.items() if v[1]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("selector", help="an exported selector .pt")
    ap.add_argument("--checkpoint", default="", help="a selector run's checkpoint: its curriculum tiles")
    ap.add_argument("--envs", type=int, default=128)
    ap.add_argument("--steps", type=int, default=150, help="selector steps (0.2 s) per arm")
    ap.add_argument("--below", type=float, default=0.4, help="m/s: walk below this command")
    ap.add_argument("--window", type=int, default=10, help="selector steps after a switch in which a fall counts")
    ap.add_argument("--arms", nargs="+", default=list(ARMS), choices=ARMS)
    ap.add_argument("--dither", type=float, default=0.3, help="the dither arm's walk probability")
    ap.add_argument("--command-accel", type=float, default=None,
                    help="m/s^2, the env's command slew (default: the YAML's; 0: raw steps)")
    ap.add_argument("--flat", action="store_true", help="flat ground, no randomisation")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json", default="")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    selector = torch.jit.load(args.selector)
    res = {}
    for arm in args.arms:
        res[arm] = r = run_arm(arm, args, selector)
        for part in ("all", "low", "high"):
            a = r[part]
            print(f"{arm:14s} {part:4s} n={a['n']:6d} total {a['total']:+.4f}  "
                  + "  ".join(f"{t} {a[t]:+.4f}" for t in SR.TERMS), flush=True)
        print(f"{arm:14s} share {r['share']}", flush=True)
        by_gait = r["low_two_step_by_gait"].items()
        print(f"{arm:14s} switches (count, fell within {args.window} steps): "
              + "  ".join(f"{k} {v['count']}/{v['fell_within_window']}" for k, v in r["switches"].items()), flush=True)
        print(f"{arm:14s} low steps, r_t + r_t+1 by the gait drawn: "
              + "  ".join(f"{g} {v['mean']:+.4f} (n={v['n']})" for g, v in by_gait), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "arms": res}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
