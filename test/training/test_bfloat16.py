"""The bfloat16 estimator encoder: close to float32, exported as float32, and its CPU fallback."""

import numpy as np
import pytest
import torch
from train_testutil import one_update, small_env

from multigait_control.core.policy_file import load_policy
from multigait_control.training.config import build, load_config
from multigait_control.training.export import export_policy


def test_encoder_bf16_keeps_float32_outputs_close_to_float32_and_exports_float32(tmp_path):
    """model.encoder_bf16 runs only the history encoder's products in bfloat16: its outputs
    come back as float32 within bfloat16 rounding of the float32 encoder, the PPO update
    runs, and the exported policy is the float32 network (no autocast in TorchScript)."""
    env = small_env()
    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=true"])
    alg = build(cfg, env)
    actor = alg.get_policy()
    assert actor.encoder_bf16
    x = torch.randn(64, actor.policy_dim + actor.history_dim)
    with torch.no_grad():
        z16, lv16, v16 = actor.encode(x)
        actor.encoder_bf16 = False
        z32, lv32, v32 = actor.encode(x)
        actor.encoder_bf16 = True
    assert z16.dtype == torch.float32 and v16.dtype == torch.float32
    scale = float(torch.cat([z32, lv32, v32], 1).abs().max())
    err = float(torch.cat([z16 - z32, lv16 - lv32, v16 - v32], 1).abs().max())
    assert 0.0 < err < 0.05 * scale  # bfloat16 really ran, and within its rounding
    losses = one_update(alg, env)
    assert np.isfinite(losses["surrogate"]) and np.isfinite(losses["estimator_velocity"])
    record = {"seed": 1, "iterations": 1, "steps": 64, "wall_time_s": 1.0, "config": cfg}
    p = load_policy(export_policy(alg, env.cfg, record, tmp_path / "trot.pt"), gait="trot")
    xin = torch.randn(3, 803)
    actor.encoder_bf16 = False
    actor.eval()
    from tensordict import TensorDict

    with torch.no_grad():
        ref = actor(TensorDict({"policy": xin[:, :53], "history": xin[:, 53:]}, batch_size=[3]))
        torch.testing.assert_close(p.module(xin), ref, rtol=1e-5, atol=1e-6)


def test_encoder_bf16_on_a_cpu_without_native_bfloat16_warns_and_keeps_the_recipe(monkeypatch):
    """Emulated bfloat16 made training 5.4x slower on an AVX2 CPU: build says so, and still
    builds what the recipe asks for (its numerics are part of the record)."""
    import warnings

    from multigait_control.training import model

    env = small_env()
    monkeypatch.setattr(model, "native_bf16", lambda: False)
    with pytest.warns(UserWarning, match="encoder_bf16=false"):
        alg = build(load_config("trot", None, ["model.encoder_bf16=true"]), env)
    assert alg.get_policy().encoder_bf16
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not build(load_config("trot", None, ["model.encoder_bf16=false"]), env).get_policy().encoder_bf16
        monkeypatch.setattr(model, "native_bf16", lambda: True)
        assert build(load_config("trot", None, ["model.encoder_bf16=true"]), env).get_policy().encoder_bf16
