"""Training benchmark (not a test): one run, printed.

Environment steps per second of PPO training (collection + update), the share of wall
time in physics (the MuJoCo rollout call), in our environment code (the rest of
``GaitEnv.step``) and in the PPO update (and policy inference), and raw ``mj_step``
throughput on the same model (one thread, and the rollout on the same thread count); and
the update's arithmetic: the floating-point operations its matrix products need per
iteration (``update_flop``), the rate it ran at, and the rate a plain float32 matrix product
of the encoder's first layer reaches on this CPU with the update's threads, so one can read
how close the update is to what the CPU can do.
Target: our environment code adds at most 50 % to the physics time.

    python -m multigait_control.training.train_benchmark [--gait trot] [--iterations 5] [--nthread 2]
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import torch
import torch.nn as nn

from multigait_control.training.config import build, load_config, make_env_config
from multigait_control.training.env import GaitEnv
from multigait_control.training.model import native_bf16
from multigait_control.training.runner import rollout


def raw_mj_step(model, steps: int = 5000) -> float:
    d = mujoco.MjData(model)
    mujoco.mj_resetData(model, d)
    d.qpos[2] = 0.32
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, d)
    return steps / (time.perf_counter() - t)


def linear_macs(module: nn.Module) -> int:
    """Multiply-adds of one sample through every nn.Linear in ``module``."""
    return sum(m.in_features * m.out_features for m in module.modules() if isinstance(m, nn.Linear))


def train_macs(module: nn.Module, input_grad: bool) -> int:
    """Multiply-adds of one sample through ``module``'s nn.Linear layers, forward and backward:
    the forward, the weight gradient and the input gradient of each layer, except the first
    layer's input gradient when the module's input needs none (autograd skips it)."""
    layers = [m for m in module.modules() if isinstance(m, nn.Linear)]
    first = layers[0].in_features * layers[0].out_features if layers and not input_grad else 0
    return 3 * linear_macs(module) - first


def update_flop(alg, transitions: int) -> float:
    """Floating-point operations of the matrix products in one ``EstimatorPPO.update`` over
    ``transitions`` samples: PPO's epochs through actor and critic, the estimator's epochs
    through encoder and decoder, and the two KL probes on every 6th sample (forward only).
    Backward passes as ``train_macs``: the encoder and the critic read the (normalised)
    observations, which need no gradient; the backbone and the decoder read the encoder's
    output, which does. A mirrored batch (``ppo.symmetry=augment``) doubles PPO's samples."""
    actor, critic = alg._raw_actor, alg._raw_critic
    encoder = train_macs(actor.encoder, input_grad=False)
    ppo_samples = transitions * alg.num_learning_epochs
    if alg.symmetry is not None and alg.symmetry.use_data_augmentation:
        ppo_samples *= 2
    macs = (ppo_samples * (encoder + train_macs(actor.mlp, True) + train_macs(critic, False))
            + transitions * alg.estimator_epochs * (encoder + train_macs(actor.decoder, True))
            + 2 * (transitions // 6) * (linear_macs(actor.encoder) + linear_macs(actor.mlp)))
    return 2.0 * macs


def matmul_flops_per_s(rows: int, inner: int, cols: int, threads: int, seconds: float = 1.0) -> float:
    """float32 rate (FLOP/s) of (rows x inner) @ (inner x cols) on ``threads`` torch threads."""
    torch.set_num_threads(threads)
    a, b = torch.randn(rows, inner), torch.randn(inner, cols)
    for _ in range(3):
        a @ b
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a @ b
        n += 1
    return 2.0 * rows * inner * cols * n / (time.perf_counter() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gait", default="trot")
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--nthread", type=int, default=2)
    ap.add_argument("--collect-threads", type=int, default=None, help="torch threads while collecting")
    ap.add_argument("--update-threads", type=int, default=None, help="torch threads in the PPO update")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config entry")
    ap.add_argument("--json", default="")
    a = ap.parse_args(argv)
    cfg = load_config(a.gait, None, [f"env.nthread={a.nthread}", *a.set])
    collect_threads = a.collect_threads or cfg["runner"]["collect_threads"]
    update_threads = a.update_threads or cfg["runner"]["update_threads"]
    env = GaitEnv(make_env_config(cfg))
    alg = build(cfg, env)
    n_steps = cfg["runner"]["num_steps_per_env"]

    def iteration() -> float:
        """One PPO iteration; returns the seconds spent in the update."""
        rollout(env, alg, env.get_observations(), n_steps, collect_threads)
        tu = time.perf_counter()
        torch.set_num_threads(update_threads)
        alg.update()
        return time.perf_counter() - tu

    iteration()  # warm-up
    env.timing.update(step_s=0.0, physics_s=0.0, steps=0)
    t0 = time.perf_counter()
    t_update = sum(iteration() for _ in range(a.iterations))
    wall = time.perf_counter() - t0
    tm = env.timing
    env_code = tm["step_s"] - tm["physics_s"]
    transitions = n_steps * env.num_envs
    flop = update_flop(alg, transitions)
    res = {
        "num_envs": env.num_envs, "nthread": a.nthread, "collect_threads": collect_threads,
        "update_threads": update_threads, "num_models": env.num_models, "physics_dt": env.cfg.physics_dt,
        "env_steps_per_s": round(tm["steps"] / wall),
        "share_physics": round(tm["physics_s"] / wall, 3),
        "share_env_code": round(env_code / wall, 3),
        "share_ppo_update": round(t_update / wall, 3),
        "share_inference_and_storage": round((wall - tm["step_s"] - t_update) / wall, 3),
        "env_code_over_physics": round(env_code / tm["physics_s"], 3),
        "raw_mj_step_per_s_1thread": round(raw_mj_step(env.base_model)),
        "rollout_substeps_per_s": round(tm["steps"] * env.nsub / tm["physics_s"]),
        "update_gflop_per_iteration": round(flop / 1e9, 1),
        "update_gflop_per_s": round(flop * a.iterations / t_update / 1e9, 1),
        # the encoder's 750 -> 512 layer at a PPO mini-batch: two thirds of the arithmetic
        "matmul_gflop_per_s": round(matmul_flops_per_s(transitions // alg.num_mini_batches,
                                                       alg._raw_actor.history_dim, 512, update_threads) / 1e9, 1),
        # emulated bfloat16 is several times slower: a result is read with the CPU it ran on
        "encoder_bf16": bool(cfg["model"]["encoder_bf16"]),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(), "native_bf16": native_bf16(),
    }
    for k, v in res.items():
        print(f"{k:32s} {v}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

