"""CPU profile of training iterations: py-spy stacks of the training benchmark, by phase and function.

    py-spy record --idle -r 200 -f raw -o prof.raw -- \\
        python -m multigait_control.training.train_benchmark --iterations 8
    python -m multigait_control.training.cpu_profile prof.raw > /tmp/training_iteration_pyspy.txt

Only the timed iterations count (stacks under the benchmark's ``iteration``). Phases:
the rsl_rl PPO update, the estimator pass, physics (mujoco.rollout), our env code
(GaitEnv.step outside physics), policy inference, storage and returns. Within each, the
deepest frame in our code, rsl_rl, torch.nn/optim/autograd, tensordict or mujoco. With
``--idle``, time the main thread spends waiting (in MuJoCo's rollout threads) counts too.
"""

from __future__ import annotations

import argparse
import collections
import re

LIBS = ("multigait_control", "rsl_rl/", "torch/nn/modules", "torch/optim", "torch/autograd", "tensordict/", "mujoco/")
PHASES = (  # (phase, a frame that marks it), first match wins
    ("PPO update (rsl_rl PPO.update)", "update (rsl_rl/algorithms/ppo.py)"),
    ("estimator pass (EstimatorPPO.update)", "update (multigait_control/training/model.py)"),
    ("physics (mujoco.rollout)", "rollout (mujoco/rollout.py)"),
    ("env code (GaitEnv.step outside physics)", "step (multigait_control/training/env.py)"),
    ("policy inference (PPO.act)", "act (rsl_rl"),
    ("storage (process_env_step)", "process_env_step"),
    ("returns (compute_returns)", "compute_returns"),
)


def summarise(lines, top: int = 6) -> str:
    """Text table of the phases' shares of the timed samples and their top functions."""
    phase, inner, total = collections.Counter(), collections.defaultdict(collections.Counter), 0
    for line in lines:
        stack, _, count = line.rstrip().rpartition(" ")
        if not stack:
            continue
        frames = [re.sub(r" \((.*):\d+\)", r" (\1)", f) for f in stack.split(";")]
        joined = ";".join(frames)
        if "iteration (multigait_control/training/train_benchmark.py)" not in joined:
            continue
        n = int(count)
        total += n
        ph = next((name for name, mark in PHASES if mark in joined), "other")
        phase[ph] += n
        inner_frame = next((f for f in reversed(frames) if any(k in f for k in LIBS)), frames[-1])
        inner[ph][inner_frame] += n
    out = [f"samples in the timed iterations: {total}"]
    for ph, n in phase.most_common():
        out.append(f"{100 * n / total:5.1f} %  {ph}")
        out += [f"          {100 * m / total:5.1f} %  {f}" for f, m in inner[ph].most_common(top)]
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("raw", help="py-spy raw (collapsed stacks) file")
    a = ap.parse_args(argv)
    with open(a.raw) as f:
        print(summarise(f))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
