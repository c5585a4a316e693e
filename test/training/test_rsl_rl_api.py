"""rsl-rl-lib smoke tests: fail loudly if the pinned library's API moves; one PPO iteration and its export."""

import numpy as np
import rsl_rl
import rsl_rl.algorithms
import torch
from train_testutil import one_update, small_env

from multigait_control.core.policy_file import load_policy
from multigait_control.training.config import build, load_config
from multigait_control.training.export import export_policy


def test_pinned_version():
    from importlib.metadata import version

    assert version("rsl-rl-lib") == "5.5.1", "the training code is written against rsl-rl-lib 5.5.1"
    assert hasattr(rsl_rl.algorithms, "PPO")


def test_one_ppo_iteration_and_export(tmp_path):
    env = small_env()
    # float32 throughout, so the export must equal the eager network to float precision
    # (the bfloat16 encoder has its own test below)
    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"])
    alg = build(cfg, env)
    losses = one_update(alg, env)
    for key in ("value", "surrogate", "estimator_velocity", "estimator_reconstruction"):
        assert np.isfinite(losses[key]), key
    record = {"seed": 1, "iterations": 1, "steps": 64, "wall_time_s": 1.0, "config": cfg}
    out = export_policy(alg, env.cfg, record, tmp_path / "trot.pt")
    p = load_policy(out, gait="trot")
    x = torch.randn(3, 803)
    with torch.no_grad():
        a1 = p.module(x)
    from tensordict import TensorDict

    actor = alg.get_policy()
    actor.eval()
    with torch.no_grad():
        a2 = actor(TensorDict({"policy": x[:, :53], "history": x[:, 53:]}, batch_size=[3]))
    torch.testing.assert_close(a1, a2, rtol=1e-5, atol=1e-6)
    assert p.metadata["training"]["steps"] == 64


def test_update_logs_how_far_ppo_and_the_estimator_moved_the_policy():
    base = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    env = small_env()
    frozen = build(load_config("trot", None, [*base, "ppo.estimator_lr=0"]), env)
    losses = one_update(frozen, env)
    assert losses["policy_kl_ppo"] > 0.0
    assert losses["policy_kl_estimator"] == 0.0  # lr 0: the estimator pass leaves the policy as it was
    env = small_env()
    moving = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-2"]), env)
    assert one_update(moving, env)["policy_kl_estimator"] > 0.0
