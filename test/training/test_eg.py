"""The EG baseline's training support: no phase input, no gait schedule, its own export name."""

import dataclasses

import numpy as np
import pytest

from multigait_control.core.observation import ObservationBuilder, ObservationConfig
from multigait_control.training.config import load_config, make_env_config
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_control.training.export import policy_metadata


def test_the_observation_without_phase_drops_the_segment():
    cfg = ObservationConfig(phase_input=False)
    assert [name for name, _ in cfg.layout()] == ["proprio", "command", "last_action", "history"]
    assert cfg.policy_dim == 45 and cfg.obs_dim == ObservationConfig().obs_dim - 8
    assert cfg.to_metadata()["phase_input"] is False and "phase_input" not in ObservationConfig().to_metadata()
    b = ObservationBuilder(2, cfg)
    b.reset(np.arange(2), np.zeros((2, 30)))
    obs = b.build(np.ones((2, 30)), np.array([[1.0, 0, 0]] * 2), np.full((2, 8), 7.0), np.full((2, 12), 3.0))
    assert obs.shape == (2, cfg.obs_dim) and not np.any(obs == 7.0)  # no phase anywhere
    np.testing.assert_allclose(obs[:, 30:33], [[2.0, 0, 0]] * 2)
    np.testing.assert_allclose(obs[:, 33:45], 3.0)


@pytest.fixture(scope="module")
def envs():
    base = EnvConfig(num_envs=3, num_models=1, randomize=False, curriculum=False, projectile_rate=0.0, seed=4)
    return GaitEnv(base), GaitEnv(dataclasses.replace(base, obs=ObservationConfig(phase_input=False)))


def test_the_critic_keeps_its_layout_and_sees_the_actors_segments(envs):
    phase_env, eg_env = envs
    a, c = phase_env.get_observations(), eg_env.get_observations()
    assert a["critic"].shape == c["critic"].shape  # the same critic, with or without the actor's phase
    assert a["policy"].shape[1] - c["policy"].shape[1] == 8
    # the critic's shared segment is exactly the actor's command, phase and last action
    np.testing.assert_array_equal(a["critic"][:, 30:53].numpy(), a["policy"][:, 30:53].numpy())
    np.testing.assert_array_equal(c["critic"][:, 30:33].numpy(), c["policy"][:, 30:33].numpy())


def test_train_eg_config_turns_off_phase_and_schedule():
    cfg = load_config("eg", None, [])
    env = make_env_config(cfg)
    assert env.gait == "trot" and env.obs.phase_input is False
    assert env.reward.alpha["swing"] == 0.0 and env.reward.alpha["stance"] == 0.0 and env.reward.alpha["energy"] > 0
    assert env.randomize and env.curriculum  # the same randomisation and curriculum as the gaits
    assert env.terminate_on_body_contact and not env.body_contact_calves  # knee-free, as train_trot.yaml
    # the adopted trot's curriculum: Table 3's slopes at half scale for its 2,000 iterations, no stage
    trot = load_config("trot", None, [])
    assert cfg["stages"] == trot["stages"] == [] and cfg["iterations"] == trot["iterations"]
    assert cfg["env"]["curriculum_slope_scale"] == trot["env"]["curriculum_slope_scale"]


def test_eg_exports_under_its_own_name():
    env = make_env_config(load_config("eg", None, []))
    meta = policy_metadata(env, {"seed": 1})
    assert meta["gait"] == "eg" and meta["emergent_gait"] is True
    assert ["phase", 8] not in meta["observation"]["layout"]
    assert policy_metadata(dataclasses.replace(env, obs=ObservationConfig()), {})["gait"] == "trot"
