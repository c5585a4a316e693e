"""The left-right mirror of observations and actions (training.symmetry), against MuJoCo's A1."""

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict

from multigait_control.core.observation import gravity_in_body
from multigait_control.training import symmetry as S
from multigait_control.training.config import algorithm_config, build, load_config
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import THETA_PERIOD
from multigait_sim.core import SimConfig, Simulator


def test_mirroring_twice_gives_every_group_back():
    rng = torch.Generator().manual_seed(0)
    for name, m in S.group_mirrors(25).items():
        x = torch.randn(5, len(m), generator=rng)
        y = m(x)
        assert not torch.equal(y, x), name
        torch.testing.assert_close(m(y), x, rtol=0, atol=0)


def test_joint_mirror_mirrors_the_feet_of_the_model():
    """Joint angles mirrored through JOINTS put every foot at its mirror leg's foot reflected
    in the trunk's sagittal plane: the hips (about x) change sign, thighs and calves do not."""
    sim = Simulator(SimConfig())
    m, d = sim.model, sim.data
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in robot.FOOT_SITES]
    rng = np.random.default_rng(3)

    def feet(q):
        d.qpos[:] = 0.0
        d.qpos[3] = 1.0  # trunk at the origin, upright
        d.qpos[sim.ids.qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        return np.array([d.site_xpos[s] for s in sites])

    for _ in range(5):
        q = robot.DEFAULT_JOINT_POS + rng.uniform(-0.4, 0.4, 12)
        q_m = S.JOINTS(torch.as_tensor(q)).numpy()
        f, f_m = feet(q), feet(q_m)
        for i, leg in enumerate(robot.LEGS):
            j = robot.LEGS.index(S.MIRROR_LEG[leg])
            np.testing.assert_allclose(f_m[i], f[j] * [1.0, -1.0, 1.0], atol=1e-9)
    # the nominal pose is its own mirror image, so offsets from it mirror as angles do
    np.testing.assert_array_equal(S.JOINTS(torch.as_tensor(robot.DEFAULT_JOINT_POS)).numpy(), robot.DEFAULT_JOINT_POS)


def test_gravity_and_angular_velocity_mirror_with_the_trunk():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q_m = q * [1.0, -1.0, 1.0, -1.0]  # M R M for M = diag(1, -1, 1)
    np.testing.assert_allclose(gravity_in_body(q_m), S.POLAR(torch.as_tensor(gravity_in_body(q))).numpy(),
                               atol=1e-12)
    # body-frame angular velocity: omega_b = R^T omega_w; mirrored, (M R M)^T (-M omega_w)
    for quat in q[:5]:
        r = np.empty(9)
        mujoco.mju_quat2Mat(r, quat)
        r = r.reshape(3, 3)
        mirror = np.diag([1.0, -1.0, 1.0])
        w = rng.normal(size=3)
        w_b_m = (mirror @ r @ mirror).T @ (-mirror @ w)
        np.testing.assert_allclose(w_b_m, S.AXIAL(torch.as_tensor(r.T @ w)).numpy(), atol=1e-12)


def test_phase_and_contacts_swap_legs():
    phase = torch.arange(8.0)[None]  # [sin, cos] of FR, FL, RR, RL
    assert S.PHASE(phase).tolist() == [[2.0, 3.0, 0.0, 1.0, 6.0, 7.0, 4.0, 5.0]]
    assert S.CONTACTS(torch.tensor([[1.0, 0.0, 0.0, 1.0]])).tolist() == [[0.0, 1.0, 1.0, 0.0]]
    assert S.COMMAND(torch.tensor([[0.5, 0.25, 0.75]])).tolist() == [[0.5, -0.25, -0.75]]


def test_a_mirrored_trot_is_the_trot_half_a_period_on():
    """Under the mirror the trot's phase signal is its own signal half a period later, so the
    augmented samples stay inside the commanded gait."""
    from multigait_control.core import phase as P
    from multigait_msgs_py.gait_table import GAITS

    offsets = np.asarray(GAITS["trot"].phase_offset)
    u = np.linspace(0, 1, 7, endpoint=False)[:, None]
    sig = P.phase_signal(P.phase_from_clock(u + offsets / P.TWO_PI, 0.5))
    later = P.phase_signal(P.phase_from_clock(u + 0.5 + offsets / P.TWO_PI, 0.5))
    np.testing.assert_allclose(S.PHASE(torch.as_tensor(sig)).numpy(), later, atol=1e-12)


def test_data_augmentation_doubles_the_batch_and_refuses_unknown_groups():
    env = GaitEnv(EnvConfig(gait="trot", num_envs=4, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0))
    obs = env.get_observations()
    assert {k: v.shape[-1] for k, v in obs.items()} == {k: len(m) for k, m in S.group_mirrors(25).items()}
    a = torch.randn(4, 12)
    obs2, a2 = S.data_augmentation(env, obs, a)
    assert obs2.batch_size[0] == 8 and a2.shape == (8, 12)
    torch.testing.assert_close(a2[4:, [3, 4, 5]], a[:, [0, 1, 2]] * torch.tensor([-1.0, 1.0, 1.0]))
    assert S.data_augmentation(env, None, a)[0] is None and S.data_augmentation(env, obs, None)[1] is None
    with pytest.raises(KeyError, match="no mirror"):
        S.mirror_observations(TensorDict({"height_scan": torch.zeros(2, 3)}, batch_size=[2]))


def test_the_critics_reward_state_mirrors_as_a_command():
    from multigait_control.training.rewards import RewardConfig

    env = GaitEnv(EnvConfig(gait="trot", num_envs=4, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0,
                            reward=RewardConfig(velocity_filter_periods=1.0)))
    env.vel_filtered[:] = [0.3, 0.05, -0.2]
    obs = env._compute_obs(np.zeros((4, 12)), np.zeros((4, 4)), np.zeros(4))
    assert {k: v.shape[-1] for k, v in obs.items()} == {k: len(m) for k, m in S.group_mirrors(25, True).items()}
    mirrored = S.data_augmentation(env, obs, None)[0]["critic"][4:]
    torch.testing.assert_close(mirrored[:, -3:], torch.tensor([[0.3, -0.05, 0.2]]).expand(4, 3))


def test_the_gait_frequency_input_is_kept_by_the_mirror():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training.rewards import RewardConfig

    env = GaitEnv(EnvConfig(gait="trot", num_envs=4, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0,
                            reward=RewardConfig(velocity_filter_periods=1.0),
                            obs=ObservationConfig(frequency_input=True)))
    env.vel_filtered[:] = [0.3, 0.05, -0.2]
    obs = env._compute_obs(np.zeros((4, 12)), np.zeros((4, 4)), np.zeros(4))
    assert {k: v.shape[-1] for k, v in obs.items()} == {k: len(m) for k, m in S.group_mirrors(25, True, True).items()}
    mirrored = S.data_augmentation(env, obs, None)[0]
    freq = torch.as_tensor(1.0 / env.theta[:, THETA_PERIOD], dtype=torch.float32)
    torch.testing.assert_close(mirrored["policy"][4:, 53], freq)
    torch.testing.assert_close(mirrored["critic"][4:, -1], freq)
    torch.testing.assert_close(mirrored["critic"][4:, -4:-1], torch.tensor([[0.3, -0.05, 0.2]]).expand(4, 3))


def test_symmetry_config_reaches_ppo_and_an_update_runs():
    assert "symmetry_cfg" not in algorithm_config({"entropy_coef": 0.001})
    with pytest.raises(ValueError, match="ppo.symmetry"):
        algorithm_config({"symmetry": "both"})
    env = GaitEnv(EnvConfig(gait="trot", num_envs=16, num_models=2, nthread=1, terrain_levels=2, tile_size=4.0))
    for mode in ("augment", "mirror_loss"):
        cfg = load_config("trot", None, ["runner.num_steps_per_env=4", f"ppo.symmetry={mode}"])
        alg = build(cfg, env)
        assert alg.symmetry.use_data_augmentation == (mode == "augment")
        from multigait_control.training.runner import rollout

        rollout(env, alg, env.get_observations(), 4, torch.get_num_threads())
        losses = alg.update()
        assert np.isfinite(losses["symmetry"]) and np.isfinite(losses["surrogate"])


def test_mirror_symmetry_loss_equals_rsl_rls_without_the_extra_pass():
    from rsl_rl.extensions import Symmetry

    from multigait_control.training.runner import rollout

    env = GaitEnv(EnvConfig(gait="trot", num_envs=16, num_models=2, nthread=1, terrain_levels=2, tile_size=4.0))
    for mode in ("augment", "mirror_loss"):
        cfg = load_config("trot", None, ["runner.num_steps_per_env=4", f"ppo.symmetry={mode}"])
        alg = build(cfg, env)
        assert isinstance(alg.symmetry, S.MirrorSymmetry)
        rollout(env, alg, env.get_observations(), 4, torch.get_num_threads())
        batch = next(alg.storage.mini_batch_generator(1, 1))
        b = batch.observations.batch_size[0]
        alg.symmetry.augment_batch(batch, b)
        alg.actor(batch.observations, stochastic_output=True)  # PPO's forward pass
        ours = alg.symmetry.compute_loss(alg.actor, batch, b)
        reference = Symmetry(env, S.data_augmentation, alg.symmetry.use_data_augmentation,
                             alg.symmetry.use_mirror_loss, 1.0).compute_loss(alg.actor, batch, b)
        torch.testing.assert_close(ours, reference, rtol=1e-5, atol=1e-8)
        assert ours.requires_grad == (mode == "mirror_loss")
