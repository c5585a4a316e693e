"""Why does the trained selector's decision chatter at held commands, and what does holding it cost?

In the demo ramp (results/demo) the adopted selector changes its frequency at almost every
0.2 s decision (1.2 <-> 2.2 Hz within the trot) and flips trot <-> gallop every 0.2 s near
1.2 m/s. This measures, at held commands in the selector's training env on flat ground
(no randomisation, the 0.1 m/s command noise, every robot starting in Table 5's gait):

- the chatter: gait switches and mean |delta f| (Hz) per decision;
- its cause: the finite-difference gain of the chosen frequency on the previous decision's
  frequency in the observation (d f_t / d f_{t-1}); a gain below -1 makes a period-2
  oscillation of the closed loop f_t = g(f_{t-1}) wherever g crosses the diagonal;
- per decision filter (``--filters``), tracking RMSE (m/s), CoT (summed |joint power|, and
  the printed |q_dot^T tau| is not available in the env: see evaluation.paper for both),
  falls and the chatter again. Filter ``margin:dwell:alpha``: a new gait needs its logit
  ``margin`` above the held gait's, a gait is held at least ``dwell`` decisions, and within
  a gait the frequency moves by ``alpha`` of the way to the selector's (1: none).

    python -m experiments.selector_chatter policies/selector.pt --json out.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from experiments.selector_gait_probabilities import held_env
from multigait_control.core import metrics
from multigait_control.core.selection import DecisionFilterConfig, hold_decisions
from multigait_control.core.selector_observation import normalised_frequency
from multigait_msgs_py.gait_table import GAIT_NAMES

COMMANDS = (0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 2.3)
PERIOD_S = 0.2  # s, the selector's decision period: a dwell of k decisions is k x this


class Filter:
    """The decision filter of the module docstring for N robots: core.selection.hold_decisions,
    the stack's rule, with its state kept here (also across an env reset)."""

    def __init__(self, n: int, margin: float, dwell: int, alpha: float):
        self.config = DecisionFilterConfig(margin=margin, min_dwell_s=dwell * PERIOD_S, frequency_smoothing=alpha,
                                           period_s=PERIOD_S)
        self.gait = np.full(n, -1)
        self.freq = np.zeros(n)
        self.held = np.zeros(n, int)

    def __call__(self, out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        logits, freqs = out[:, :3], out[:, 3:]
        rows = np.arange(len(out))
        want = logits.argmax(1)
        cur = np.where(self.gait < 0, want, self.gait)
        self.gait, self.freq, self.held = hold_decisions(
            want, freqs[rows, want], freqs[rows, cur], self.gait, self.freq, self.held, self.config,
            lead=logits[rows, want] - logits[rows, cur])
        return self.gait, self.freq


def parse_filter(s: str) -> tuple[float, int, float]:
    m, d, a = s.split(":")
    return float(m), int(d), float(a)


def frequency_gain(selector, obs: torch.Tensor, gait: np.ndarray, h: float = 0.1) -> np.ndarray:
    """d f_t / d f_{t-1} (N,) of the chosen gait's frequency, central difference of ``h`` Hz."""
    up, dn = obs.clone(), obs.clone()
    up[:, -1] += h
    dn[:, -1] -= h
    with torch.no_grad():
        fu, fd = selector(up)[:, 3:], selector(dn)[:, 3:]
    idx = torch.as_tensor(gait)[:, None]
    return ((fu.gather(1, idx) - fd.gather(1, idx))[:, 0] / (2 * h)).numpy()


def run(path: str, filt: tuple[float, int, float] | None, commands=COMMANDS, repeats: int = 4, steps: int = 50,
        seed: int = 1, gallop_frequency: float | None = None) -> list[dict]:
    """Per command, the decisions' statistics and the env's mean reward per step (eqs. 20-24);
    ``gallop_frequency`` (Hz) replaces the selector's frequency whenever it gallops."""
    cmd = np.repeat(np.asarray(commands, float), repeats)
    env = held_env(cmd, seed)
    selector = torch.jit.load(path)
    f = Filter(len(cmd), *filt) if filt else None
    obs = env.get_observations()
    acc = {k: np.zeros(len(cmd)) for k in ("switch", "dfreq", "sq_err", "power", "speed", "falls", "gain", "n",
                                          "reward")}
    prev_g, prev_f = None, None
    for k in range(10 + steps):
        with torch.no_grad():
            out = selector(obs["policy"])
        if f is None:
            g = out[:, :3].argmax(1).numpy()
            fr = out[:, 3:].gather(1, torch.as_tensor(g)[:, None])[:, 0].numpy()
        else:
            g, fr = f(out.numpy())
        if k >= 10:
            acc["gain"] += frequency_gain(selector, obs["policy"], g)
        if gallop_frequency is not None:
            fr = np.where(g == GAIT_NAMES.index("gallop"), gallop_frequency, fr)
        u = normalised_frequency(g, fr)
        obs, reward, _, extras = env.step(torch.as_tensor(np.stack([g, u], 1), dtype=torch.float32))
        m = extras["selector"]
        if k >= 10:
            acc["switch"] += g != prev_g
            acc["dfreq"] += np.where(g == prev_g, np.abs(fr - prev_f), 0.0)
            acc["sq_err"] += m["speed_error"] ** 2
            acc["power"] += m["power"]
            acc["speed"] += m["speed"]
            acc["falls"] += m["falls"] > 0
            acc["n"] += 1
            acc["reward"] += reward.numpy()
            acc.setdefault("mass", m["mass"])
            acc.setdefault("share", np.zeros((len(cmd), 3)))
            acc["share"] += np.eye(3)[g]
            acc.setdefault("freq", np.zeros((len(cmd), 3)))
            acc["freq"] += np.eye(3)[g] * fr[:, None]
        prev_g, prev_f = g, fr
    rows = []
    for i, v in enumerate(commands):
        s = slice(i * repeats, (i + 1) * repeats)
        n = acc["n"][s].sum()
        cot = metrics.cost_of_transport(acc["power"][s].sum() / n, float(np.mean(acc["mass"][s])),
                                        acc["speed"][s].sum() / n)
        rows.append({"command": v, "switches_per_decision": float(acc["switch"][s].sum() / n),
                     "mean_abs_dfreq_hz": float(acc["dfreq"][s].sum() / n),
                     "frequency_gain": float(acc["gain"][s].sum() / n),
                     "rmse": float(np.sqrt(acc["sq_err"][s].sum() / n)), "cot": float(cot),
                     "fall_steps": int(acc["falls"][s].sum()), "mean_speed": float(acc["speed"][s].sum() / n),
                     "reward_per_step": float(acc["reward"][s].sum() / n),
                     "mean_frequency_hz": {name: (float(acc["freq"][s, j].sum() / c) if (c := acc["share"][s, j].sum())
                                                  else None) for j, name in enumerate(GAIT_NAMES)},
                     "share": dict(zip(GAIT_NAMES, np.round(acc["share"][s].sum(0) / n, 3).tolist()))})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("selector")
    ap.add_argument("--filters", nargs="*", default=["none", "1.0:5:0.3"])
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--gallop-frequency", type=float, help="Hz: replaces the selector's whenever it gallops")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    result = {"selector": a.selector, "steps": a.steps, "repeats": a.repeats, "seed": a.seed,
              "gallop_frequency": a.gallop_frequency, "filters": {}}
    for name in a.filters:
        rows = run(a.selector, None if name == "none" else parse_filter(name), repeats=a.repeats, steps=a.steps,
                   seed=a.seed, gallop_frequency=a.gallop_frequency)
        result["filters"][name] = rows
        print(f"filter {name}")
        for r in rows:
            print(f"  {r['command']:4.1f} m/s  switches/dec {r['switches_per_decision']:.3f}  |df| "
                  f"{r['mean_abs_dfreq_hz']:.3f} Hz  gain {r['frequency_gain']:+.2f}  RMSE {r['rmse']:.3f}  CoT "
                  f"{r['cot']:.3f}  speed {r['mean_speed']:.2f}  reward {r['reward_per_step']:+.3f}  "
                  f"falls {r['fall_steps']}  "
                  + " ".join(f"{g} {r['share'][g]:.2f}"
                             + (f" at {f:.2f} Hz" if (f := r['mean_frequency_hz'][g]) else "") for g in GAIT_NAMES))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
