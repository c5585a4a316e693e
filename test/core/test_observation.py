import numpy as np
import pytest

from multigait_control.core.observation import (
    ObservationBuilder,
    ObservationConfig,
    gravity_in_body,
    proprio_state,
    scale_command,
    vector_in_body,
)
from multigait_msgs_py import robot


def test_gravity_in_body_hand_values():
    np.testing.assert_allclose(gravity_in_body(np.array([[1.0, 0, 0, 0]])), [[0, 0, -1]], atol=1e-12)
    # Rolled +90 deg about x: world -z is body -y... gravity appears along +y? R^T(0,0,-1) = (0, -1, 0)... check:
    c = np.cos(np.pi / 4)
    g = gravity_in_body(np.array([[c, c, 0, 0]]))
    np.testing.assert_allclose(g, [[0, -1, 0]], atol=1e-12)
    # Pitched +90 deg about y: body x points down, so gravity is along +x in the body frame.
    g = gravity_in_body(np.array([[c, 0, c, 0]]))
    np.testing.assert_allclose(g, [[1, 0, 0]], atol=1e-12)


def test_vector_in_body_is_mujocos_rotation_transposed_and_agrees_with_gravity_in_body():
    import mujoco

    rng = np.random.default_rng(3)
    quats = rng.normal(size=(5, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    vecs = rng.normal(size=(5, 3))
    for q, v, got in zip(quats, vecs, vector_in_body(quats, vecs)):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, q)
        np.testing.assert_allclose(got, mat.reshape(3, 3).T @ v, atol=1e-12)
    np.testing.assert_allclose(vector_in_body(quats, np.tile([0.0, 0.0, -1.0], (5, 1))), gravity_in_body(quats),
                               atol=1e-12)


def test_layout_dimensions():
    cfg = ObservationConfig()
    assert dict(cfg.layout()) == {"proprio": 30, "command": 3, "phase": 8, "last_action": 12, "history": 750}
    assert cfg.obs_dim == 803


def test_proprio_scaling_and_history_order():
    cfg = ObservationConfig()
    s0 = proprio_state(np.array([[0, 0, -1.0]]), np.array([[4.0, 0, 0]]), robot.DEFAULT_JOINT_POS[None] + 0.1,
                       np.full((1, 12), 20.0), cfg)
    assert s0.shape == (1, 30)
    assert s0[0, 3] == pytest.approx(1.0)  # 4 rad/s * 0.25
    np.testing.assert_allclose(s0[0, 6:18], 0.1)
    np.testing.assert_allclose(s0[0, 18:30], 1.0)  # 20 rad/s * 0.05
    b = ObservationBuilder(1, cfg)
    b.reset(np.array([0]), s0)
    s1 = s0 + 1.0
    obs = b.build(s1, np.array([[1.0, 0.0, 0.4]]), np.zeros((1, 8)), np.zeros((1, 12)))
    assert obs.shape == (1, 803)
    np.testing.assert_allclose(obs[0, :30], s1[0])
    np.testing.assert_allclose(obs[0, 30:33], scale_command(np.array([[1.0, 0.0, 0.4]]), cfg)[0])
    np.testing.assert_allclose(obs[0, 30:33], [2.0, 0.0, 0.1])
    np.testing.assert_allclose(obs[0, 53:83], s0[0])  # history newest-first: s_{t-1} = s0
    s2 = s0 + 2.0
    obs2 = b.build(s2, np.zeros((1, 3)), np.zeros((1, 8)), np.zeros((1, 12)))
    np.testing.assert_allclose(obs2[0, 53:83], s1[0])
    np.testing.assert_allclose(obs2[0, 83:113], s0[0])


def test_noise_only_with_rng():
    cfg = ObservationConfig()
    args = (np.array([[0, 0, -1.0]]), np.zeros((1, 3)), robot.DEFAULT_JOINT_POS[None], np.zeros((1, 12)), cfg)
    np.testing.assert_array_equal(proprio_state(*args), proprio_state(*args))
    noisy = proprio_state(*args, rng=np.random.default_rng(0))
    assert not np.allclose(noisy, proprio_state(*args))


def test_the_frequency_input_comes_after_the_last_action_and_must_be_given():
    from multigait_control.core.observation import ObservationBuilder, ObservationConfig

    plain, cfg = ObservationConfig(), ObservationConfig(frequency_input=True)
    assert cfg.policy_dim == plain.policy_dim + 1 and cfg.obs_dim == plain.obs_dim + 1
    assert [n for n, _ in cfg.layout()][-2:] == ["frequency", "history"]
    assert "frequency_input" not in plain.to_metadata() and cfg.to_metadata()["frequency_input"] is True
    b, s = ObservationBuilder(2, cfg), np.ones((2, 30))
    b.reset(np.arange(2), s)
    x = b.build(s, np.zeros((2, 3)), np.zeros((2, 8)), np.zeros((2, 12)), np.array([0.8, 1.6]))
    np.testing.assert_array_equal(x[:, plain.policy_dim], [0.8, 1.6])
    np.testing.assert_array_equal(x[:, cfg.policy_dim:], 1.0)  # the history follows
    with pytest.raises(ValueError, match="frequency"):
        b.build(s, np.zeros((2, 3)), np.zeros((2, 8)), np.zeros((2, 12)))
