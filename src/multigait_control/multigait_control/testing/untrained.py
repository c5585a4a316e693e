"""Untrained TorchScript gait policies with real metadata, for tests and compute benchmarks.

They have the trained policies' architecture and metadata, marked ``"untrained": true``
(the policy node warns when it loads one), so the node loads and runs them exactly like
trained ones: the right stand-in wherever behaviour does not matter but compute and
interfaces do. Never ship one in policies/.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from tensordict import TensorDict

from multigait_control.core.observation import PROPRIO_DIM, ObservationConfig
from multigait_control.training.critic_layout import PRIVILEGED_DIM
from multigait_control.training.env import EnvConfig
from multigait_control.training.export import policy_metadata
from multigait_control.training.model import EstimatorActor
from multigait_msgs_py.gait_table import GAIT_NAMES

POLICY_DIM = ObservationConfig().policy_dim


def make_actor(seed: int = 0, history: int = 25, frequency_input: bool = False) -> EstimatorActor:
    torch.manual_seed(seed)
    obs = TensorDict(
        {
            "policy": torch.zeros(2, POLICY_DIM + int(frequency_input)),
            "history": torch.zeros(2, PROPRIO_DIM * history),
            "critic": torch.zeros(2, POLICY_DIM + PRIVILEGED_DIM),
        },
        batch_size=[2],
    )
    return EstimatorActor(
        obs, {"actor": ["policy", "history"]}, "actor", 12,
        distribution_cfg={"class_name": "GaussianDistribution", "init_std": 1.0},
    )


def write_policy(path: Path, gait: str, seed: int = 0, scale: float = 0.1, frequency_input: bool = False,
                 **meta_overrides) -> Path:
    """An untrained ``gait`` policy at ``path`` whose outputs are shrunk by ``scale``; with
    ``frequency_input`` its observation carries the gait frequency (core.observation)."""
    actor = make_actor(seed, frequency_input=frequency_input)
    with torch.no_grad():
        for p in actor.mlp[-1].parameters():
            p.mul_(scale)
    module = torch.jit.script(actor.as_jit().eval())
    cfg = EnvConfig(gait=gait, obs=ObservationConfig(frequency_input=frequency_input))
    meta = policy_metadata(cfg, {"seed": seed, "iterations": 0, "steps": 0})
    meta["untrained"] = True
    meta.update(meta_overrides)

    path.parent.mkdir(parents=True, exist_ok=True)
    torch.jit.save(module, str(path), _extra_files={"metadata.json": json.dumps(meta)})
    return path


def write_policy_dir(folder: Path, seed: int = 0) -> Path:
    for i, gait in enumerate(GAIT_NAMES):
        write_policy(folder / f"{gait}.pt", gait, seed + i)
    return folder

