"""experiments.frequency_inputs: what it records on a tiny environment with an untrained actor."""

from types import SimpleNamespace

import numpy as np

from experiments import frequency_inputs as F
from multigait_control.training.config import build, load_config
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py.gait_table import THETA_PERIOD


def test_record_takes_each_environments_frequency_and_the_actors_mlp_input():
    env = GaitEnv(EnvConfig(gait="walk", num_envs=8, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0))
    alg = build(load_config("walk", None, ["model.encoder_bf16=false"]), env)
    data = F.record(SimpleNamespace(env=env, alg=alg), steps=3, warmup=2)
    assert data["policy"].shape == (3, 8, 53) and data["history"].shape == (3, 8, 750)
    assert data["latent"].shape == (3, 8, 16 + 3 + 53)  # z, v_hat, then the normalised policy group
    np.testing.assert_allclose(data["frequency"][-1], 1.0 / env.theta[:, THETA_PERIOD])
    lo, hi = env.cfg.freq_range
    assert np.all((data["frequency"] >= lo - 1e-9) & (data["frequency"] <= hi + 1e-9))
