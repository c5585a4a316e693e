"""Aggregate py-spy raw stacks of the training benchmark into phases and top functions.

    py-spy record -r 200 -f raw -o prof.raw -- python -m multigait_control.training.benchmark --iterations 8
    python scripts/profile_summary.py prof.raw
"""
import collections, re, sys
path = sys.argv[1]
phase = collections.Counter(); inner = collections.defaultdict(collections.Counter)
total = 0
for line in open(path):
    stack, _, n = line.rstrip().rpartition(" ")
    n = int(n); frames = stack.split(";")
    names = [re.sub(r" \((.*):\d+\)", r" (\1)", f) for f in frames]
    if not any("iteration (multigait_control/training/benchmark.py)" in f for f in names):
        phase["setup (env build, imports, warm-up excluded below)"] += n; continue
    total += n
    s = ";".join(names)
    if "update (multigait_control/training/model.py)" in s:
        if "super().update" in s or "update (rsl_rl/algorithms/ppo.py)" in s:
            ph = "PPO update (rsl_rl PPO.update)"
        else:
            ph = "estimator pass (EstimatorPPO.update)"
    elif "rollout (mujoco/rollout.py)" in s: ph = "physics (mujoco.rollout)"
    elif "step (multigait_control/training/env.py)" in s: ph = "env code (GaitEnv.step outside physics)"
    elif "act (rsl_rl" in s: ph = "policy inference (PPO.act)"
    elif "process_env_step" in s: ph = "storage (process_env_step)"
    elif "compute_returns" in s: ph = "returns (compute_returns)"
    else: ph = "other"
    phase[ph] += n
    # the deepest frame inside our code or rsl_rl/torch modules, for the function table
    for f in reversed(names):
        if any(k in f for k in ("multigait_control", "rsl_rl/", "torch/nn/modules", "torch/optim", "torch/autograd", "tensordict/", "mujoco/")):
            inner[ph][f] += n; break
print(f"samples in the timed iterations: {total}")
for ph, n in phase.most_common():
    if ph.startswith("setup"): continue
    print(f"{100*n/total:5.1f} %  {ph}")
    for f, m in inner[ph].most_common(6):
        print(f"          {100*m/total:5.1f} %  {f}")
