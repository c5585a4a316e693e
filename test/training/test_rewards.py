"""Each reward term of training.rewards on hand-made arrays (eqs. 10 to 18)."""

import numpy as np
import pytest

from multigait_control.core import metrics
from multigait_control.training import rewards as R


def test_kernel_is_alpha_exp_minus_beta_x_squared():
    assert R.kernel(np.array([0.0]), 2.0, 5.0)[0] == 2.0
    assert R.kernel(np.array([0.5]), 2.0, 4.0)[0] == pytest.approx(2.0 * np.exp(-1.0))


def test_velocity_error_tracks_vx_vy_and_weighted_yaw():
    cmd = np.array([[1.0, 0.0, 0.5]])
    v = np.array([[0.7, 0.4, 0.0]])
    e = R.velocity_error(cmd, v, np.array([0.1]), yaw_weight=0.5)
    assert e[0] == pytest.approx(np.sqrt(0.3**2 + 0.4**2 + (0.5 * 0.4) ** 2))


def test_orientation_error_is_zero_upright_and_grows_with_tilt():
    up = np.array([[0.0, 0.0, -1.0]])
    tilted = np.array([[np.sin(0.3), 0.0, -np.cos(0.3)]])
    assert R.orientation_error(up)[0] == 0.0
    assert R.orientation_error(tilted)[0] == pytest.approx(2 * np.sin(0.15))


def test_height_error():
    np.testing.assert_allclose(R.height_error(np.array([0.25, 0.30]), 0.28), [0.03, 0.02])


def test_swing_force_counts_only_swinging_feet():
    force = np.array([[[10.0, 20.0, 30.0, 40.0], [30.0, 20.0, 10.0, 0.0]]])  # (1, S=2, 4)
    swing = np.array([[1.0, 0.0, 0.0, 1.0]])
    assert R.swing_force(force, swing)[0] == pytest.approx(((10 + 40) + (30 + 0)) / 2)


def test_stance_velocity_counts_only_stance_feet():
    vel = np.zeros((1, 1, 4, 3))
    vel[0, 0, 0] = (3.0, 4.0, 0.0)  # 5 m/s, a swing foot: not counted
    vel[0, 0, 1] = (0.0, 0.0, 2.0)  # 2 m/s, a stance foot
    swing = np.array([[1.0, 0.0, 0.0, 0.0]])
    assert R.stance_velocity(vel, swing)[0] == pytest.approx(2.0)


def test_cost_of_transport_term_uses_the_shared_metric_with_its_speed_floor():
    qd = np.full((2, 3, 12), 1.0)
    tau = np.full((2, 3, 12), 2.0)
    cot = R.cost_of_transport(qd, tau, np.array([10.0, 10.0]), np.array([1.0, 0.0]))
    assert cot[0] == pytest.approx(24.0 / (10.0 * metrics.GRAVITY))
    assert cot[1] == pytest.approx(24.0 / (10.0 * metrics.GRAVITY * metrics.COT_SPEED_FLOOR))


def test_torque_rate_and_joint_speed_are_norms():
    assert R.torque_rate(np.array([[3.0, 4.0] + [0] * 10]), np.zeros((1, 12)))[0] == 5.0
    assert R.joint_speed(np.array([[1.0] * 4 + [0] * 8]))[0] == 2.0


def test_reward_terms_have_one_weight_each_under_the_same_name():
    cfg = R.RewardConfig()
    assert set(cfg.alpha) == set(cfg.beta) == set(R.TERMS)
    errors = {k: np.zeros(3) for k in R.TERMS}
    terms = R.reward_terms(errors, cfg)
    for k in R.TERMS:
        np.testing.assert_allclose(terms[k], cfg.alpha[k])
    errors["energy"] = np.array([1.0, 2.0, 3.0])
    assert np.all(np.diff(R.reward_terms(errors, cfg)["energy"]) < 0)


def test_energy_tracking_gate_pays_the_energy_term_only_while_the_command_is_tracked():
    import dataclasses

    cfg = R.RewardConfig()
    errors = {k: np.zeros(3) for k in R.TERMS}
    errors["energy"] = np.array([0.04, 0.04, 1.0])  # standing: CoT near zero; trotting: CoT 1
    errors["velocity"] = np.array([1.5, 0.0, 0.0])  # standing at a 1.5 m/s command; tracking
    plain = R.reward_terms(errors, cfg)["energy"]
    gated = R.reward_terms(errors, dataclasses.replace(cfg, energy_tracking_gate=True))["energy"]
    assert plain[0] > plain[2]  # the paper's form pays standing more than trotting
    assert gated[0] < 0.02 * cfg.alpha["energy"] and gated[0] < gated[2]
    np.testing.assert_allclose(gated[1:], plain[1:])  # unchanged where the command is tracked


def test_low_pass_passes_through_at_tau_zero_and_settles_on_a_constant():
    x = np.array([[1.0, -2.0, 0.5], [1.0, -2.0, 0.5]])
    tau = np.array([0.0, 1.0])
    y = R.low_pass(np.zeros((2, 3)), x, 0.02, tau)
    np.testing.assert_allclose(y[0], x[0])  # no filter
    np.testing.assert_allclose(y[1], x[1] * 0.02 / 1.02)
    for _ in range(500):  # 10 s: ten time constants
        y = R.low_pass(y, x, 0.02, tau)
    np.testing.assert_allclose(y, x, rtol=1e-4)


def test_low_pass_of_a_stride_oscillation_keeps_its_mean():
    # 0.3 m/s with a 0.15 m/s swing at four beats of a 0.8 Hz stride, filtered over one period
    t = np.arange(0.0, 20.0, 0.02)
    v = 0.3 + 0.15 * np.sin(2 * np.pi * 3.2 * t)
    y = np.zeros((1, 1))
    out = []
    for vi in v:
        y = R.low_pass(y, np.array([[vi]]), 0.02, np.array([1.25]))
        out.append(y[0, 0])
    late = np.asarray(out)[t > 10.0]
    assert abs(late.mean() - 0.3) < 0.005 and late.std() < 0.01  # the swing is gone, the mean is not


def test_a_negative_velocity_filter_is_refused():
    with pytest.raises(ValueError, match="velocity_filter_periods"):
        R.RewardConfig(velocity_filter_periods=-1.0)
