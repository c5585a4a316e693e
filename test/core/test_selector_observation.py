"""core.selector_observation: the learned selector's observation from live readings, and its action."""

import numpy as np
import pytest

from multigait_control.core.observation import ObservationConfig, gravity_in_body, proprio_state
from multigait_control.core.selector_observation import (
    FREQUENCY_RANGES,
    LiveSelectorInputs,
    SelectorObsConfig,
    frequency_of,
    gait_command,
    selector_observation,
)
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAITS


def _reading(k):
    q = robot.DEFAULT_JOINT_POS + 0.01 * k
    return q, np.full(12, 0.1 * k), np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.01 * k])


def test_live_inputs_keep_one_state_per_control_period_newest_first():
    cfg = SelectorObsConfig(history_length=3)
    live = LiveSelectorInputs(cfg, control_dt=0.02)
    assert not live.ready
    for k in range(4):
        for sub in range(4):  # four readings per 20 ms slot: only the first counts
            live.add_state(0.02 * k + 0.005 * sub, *_reading(k) if sub == 0 else _reading(99))
    live.set_height_map(np.full(91, 0.3))
    assert live.ready
    want = [proprio_state(gravity_in_body(_reading(k)[2][None]), _reading(k)[3][None], _reading(k)[0][None],
                          _reading(k)[1][None], ObservationConfig())[0] for k in (3, 2, 1)]
    np.testing.assert_allclose(live.history.states[0], want)
    obs = live.observation(np.array([1.0, 0.0, 0.2]))
    direct = selector_observation(np.full((1, 7, 13), 0.3), np.array([[1.0, 0.0, 0.2]]), live.history.states,
                                  np.array([1]), np.array([GAITS["trot"].frequency]), cfg)[0]
    np.testing.assert_array_equal(obs, direct)
    assert obs.shape == (cfg.obs_dim,) == (91 + 3 + 90 + 4,)
    live.decided(2, 3.0)
    np.testing.assert_array_equal(live.observation(np.zeros(3))[-4:], [0.0, 0.0, 1.0, 3.0])


def test_time_going_back_restarts_the_history():
    live = LiveSelectorInputs(SelectorObsConfig(history_length=2))
    for k in range(3):
        live.add_state(10.0 + 0.02 * k, *_reading(k))
    live.add_state(0.0, *_reading(5))
    assert live.count == 1


def test_a_height_map_of_the_wrong_size_is_ignored():
    live = LiveSelectorInputs()
    live.set_height_map(np.zeros(90))
    assert live.height_map is None


def test_the_frequency_stays_in_the_chosen_gaits_range():
    g = np.array([0, 1, 2, 2])
    f = frequency_of(g, np.array([-1.0, 0.0, 1.0, 7.0]))
    np.testing.assert_allclose(f, [FREQUENCY_RANGES["walk"][0], np.mean(FREQUENCY_RANGES["trot"]),
                                   FREQUENCY_RANGES["gallop"][1], FREQUENCY_RANGES["gallop"][1]])
    cmd = gait_command(0, 5.0)
    assert cmd.active_gait == "walk" and cmd.frequency == pytest.approx(FREQUENCY_RANGES["walk"][1])
    np.testing.assert_allclose(cmd.theta[:8], GAITS["walk"].theta()[:8])  # Table 4's offsets and duty
