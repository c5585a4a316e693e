"""MultiGaitEnv over the committed walk, trot and gallop: gait switches and running each gait."""

import numpy as np
import pytest

from multigait_control.training.multigait_env import GaitPolicyBank, MultiGaitEnv, multigait_env_config
from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS


@pytest.fixture(scope="module")
def bank():
    return GaitPolicyBank.from_dir(__import__("multigait_control.core.paths", fromlist=["x"]).policy_dir())


def _env(bank, gaits, speeds, seed=0):
    n = len(gaits)
    cfg = multigait_env_config(bank, num_envs=n, nthread=1, curriculum=False, randomize=False,
                               projectile_rate=0.0, init_noise=0.0, seed=seed)
    env = MultiGaitEnv(cfg, bank)
    env.set_gait_command(np.arange(n), np.eye(3)[[GAIT_NAMES.index(g) for g in gaits]],
                         np.stack([GAITS[g].theta() for g in gaits]))
    env.fixed_command = np.c_[speeds, np.zeros(n), np.zeros(n)]
    env.reset_idx(np.arange(n))
    return env


def test_the_three_committed_policies_run_without_falling_on_flat_ground(bank):
    env = _env(bank, ["walk", "trot", "gallop"], [0.3, 0.7, 1.5])
    v = []
    for _ in range(150):  # 3 s
        _, _, _, ex = env.step_policies()
        assert not ex["eval"]["fell"].any()
        v.append(ex["eval"]["lin_vel_b"][:, 0])
        assert ex["eval"]["max_joint_vel"].shape == (3,) and ex["eval"]["sub_torque"].shape[-1] == 12
    mean_v = np.mean(v[50:], axis=0)
    assert np.all(np.abs(mean_v - [0.3, 0.7, 1.5]) < 0.25), mean_v
    np.testing.assert_array_equal(env.blend_weights, np.eye(3))


def test_a_gait_switch_fades_the_weights_and_keeps_the_phase_continuous(bank):
    env = _env(bank, ["trot", "trot"], [0.6, 0.6], seed=1)
    for _ in range(50):
        env.step_policies()
    theta = GAITS["walk"].theta(1.2)
    env.set_gait_command([0], np.eye(3)[[0]], theta[None])
    dt = env.cfg.control_dt
    blend_steps = bank.blend_ticks
    weights, clocks, phases = [], [env.phase.clock.copy()], [env.phase.phase().copy()]
    for _ in range(blend_steps + 5):
        _, _, _, ex = env.step_policies()
        assert not ex["eval"]["fell"].any()
        weights.append(ex["eval"]["weights"][0].copy())
        clocks.append(env.phase.clock.copy())
        phases.append(env.phase.phase().copy())
    w = np.array(weights)
    # the cross-fade: walk's weight rises linearly over switch_blend_s, trot's falls
    np.testing.assert_allclose(w[:blend_steps, 0], np.arange(1, blend_steps + 1) / (blend_steps + 1))
    np.testing.assert_allclose(w[blend_steps:], [[1.0, 0.0, 0.0]] * 5)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    # the clock integrates at the new period from where it was: no jump
    dclock = np.mod(np.diff(np.array(clocks)[:, 0], axis=0), 1.0)
    np.testing.assert_allclose(dclock, dt * 1.2, atol=1e-9)
    # the phase moves at most by the clock's advance plus the offset and duty slews per step
    dphi = np.abs(np.angle(np.exp(1j * np.diff(np.array(phases)[:, 0], axis=0))))
    assert dphi.max() < 1.5, dphi.max()
    # the other env kept trotting
    np.testing.assert_allclose(env.theta[1], GAITS["trot"].theta())
    np.testing.assert_array_equal(env.blend_weights[1], [0.0, 1.0, 0.0])


def test_gait_commands_are_validated(bank):
    env = _env(bank, ["trot"], [0.5])
    with pytest.raises(ValueError):
        env.set_gait_command([0], [[0.5, 0.6, 0.0]], GAITS["trot"].theta()[None])
    bad = GAITS["trot"].theta()
    bad[8:12] = 0.0
    with pytest.raises(ValueError):
        env.set_gait_command([0], [[0.0, 1.0, 0.0]], bad[None])
