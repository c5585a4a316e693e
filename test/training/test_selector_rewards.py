"""The gait selector's reward terms (eqs. 20-24, training.selector_rewards) on hand-made arrays."""

import numpy as np
import pytest

from multigait_control.core.metrics import COT_SPEED_FLOOR, GRAVITY
from multigait_control.training import selector_rewards as SR


def test_tracking_is_a_gaussian_kernel_of_the_rms_error():
    r = SR.tracking(np.array([0.0, 0.2, 0.4]), beta=5.0)
    np.testing.assert_allclose(r, [1.0, np.exp(-0.2), np.exp(-0.8)])
    assert r[0] > r[1] > r[2]


def test_survival_counts_falls():
    np.testing.assert_array_equal(SR.survival(np.array([0, 1, 2])), [0.0, -1.0, -2.0])


def test_decision_change_prices_a_gait_switch_and_a_frequency_change():
    eye = np.eye(3)
    w, prev_w = eye[[1, 1, 2]], eye[[1, 0, 2]]
    f, prev_f = np.array([1.2, 1.2, 3.2]), np.array([1.2, 0.8, 2.2])
    np.testing.assert_allclose(SR.decision_change(w, f, prev_w, prev_f), [0.0, -np.sqrt(2 + 0.16), -1.0])


def test_safety_is_minus_the_largest_joint_speed():
    np.testing.assert_array_equal(SR.safety(np.array([12.0, 30.0])), [-12.0, -30.0])


def test_cot_is_minus_power_over_m_g_v_with_the_speed_floor():
    power, mass = np.array([100.0, 100.0]), np.array([12.0, 12.0])
    got = SR.cot(power, mass, np.array([1.0, 0.0]))
    np.testing.assert_allclose(got, [-100.0 / (12.0 * GRAVITY), -100.0 / (12.0 * GRAVITY * COT_SPEED_FLOOR)])


def test_reward_terms_weight_each_term_under_its_name():
    cfg = SR.SelectorRewardConfig(weights={"tracking": 2.0, "survival": 10.0, "decision": 0.5, "safety": 0.1,
                                           "cot": 3.0}, tracking_beta=5.0)
    m = {"speed_error": np.array([0.0]), "falls": np.array([1.0]), "weights": np.eye(3)[[0]],
         "frequency": np.array([0.8]), "prev_weights": np.eye(3)[[1]], "prev_frequency": np.array([0.8]),
         "max_joint_speed": np.array([20.0]), "power": np.array([GRAVITY * 12.0]), "mass": np.array([12.0]),
         "speed": np.array([1.0])}
    t = SR.reward_terms(m, cfg)
    assert set(t) == set(SR.TERMS)
    np.testing.assert_allclose([t[k][0] for k in SR.TERMS], [2.0, -10.0, -0.5 * np.sqrt(2), -2.0, -3.0])


def test_reward_config_names_exactly_the_terms():
    with pytest.raises(ValueError):
        SR.SelectorRewardConfig(weights={"tracking": 1.0})


def test_the_yaml_weights_name_the_terms():
    import yaml

    from multigait_control.core.paths import config_dir

    cfg = yaml.safe_load((config_dir() / "train_selector.yaml").read_text())
    assert set(cfg["env"]["reward"]["weights"]) == set(SR.TERMS)
