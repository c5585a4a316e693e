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


def _state(k):
    r = _reading(k)
    return proprio_state(gravity_in_body(r[2][None]), r[3][None], r[0][None], r[1][None], ObservationConfig())[0]


def test_live_inputs_keep_one_state_per_control_period_newest_first():
    cfg = SelectorObsConfig(history_length=3)
    live = LiveSelectorInputs(cfg, control_dt=0.02)
    assert not live.ready()
    for k in range(4):
        for sub in range(4):  # four readings per 20 ms slot: only the first counts
            live.add_state(0.02 * k + 0.005 * sub, *_reading(k) if sub == 0 else _reading(99))
    live.set_height_map(np.full(91, 0.3))
    assert live.ready()
    obs = live.observation(np.array([1.0, 0.0, 0.2]))
    history = np.stack([_state(k) for k in (3, 2, 1)])[None]
    direct = selector_observation(np.full((1, 7, 13), 0.3), np.array([[1.0, 0.0, 0.2]]), history,
                                  np.array([1]), np.array([GAITS["trot"].frequency]), cfg)[0]
    np.testing.assert_array_equal(obs, direct)
    assert obs.shape == (cfg.obs_dim,) == (91 + 3 + 90 + 4,)
    live.decided(2, 3.0)
    np.testing.assert_array_equal(live.observation(np.zeros(3))[-4:], [0.0, 0.0, 1.0, 3.0])


def test_the_tick_at_t_sees_the_robot_at_t_not_what_came_after():
    """The lock-step sim runs up to a gait delay ahead of the selector: readings of a later
    instant may be there when the tick at t runs, and must not enter its observation."""
    cfg = SelectorObsConfig(history_length=3)
    live = LiveSelectorInputs(cfg, control_dt=0.02)
    for k in range(6):
        live.add_state(0.02 * k, *_reading(k))
    live.set_height_map(np.full(91, 0.3), stamp=0.0)
    live.set_height_map(np.full(91, 0.5), stamp=0.2)  # of a later instant than the tick below
    obs = live.observation(np.zeros(3), t=0.06)
    layout = dict(cfg.layout())
    hist = obs[91 + 3: 91 + 3 + layout["proprio_history"]].reshape(3, -1)
    np.testing.assert_allclose(hist, [_state(k) for k in (3, 2, 1)])
    np.testing.assert_array_equal(obs[:91], 0.3)
    np.testing.assert_array_equal(live.observation(np.zeros(3))[:91], 0.5)  # t None: the newest
    assert not live.ready(0.02)  # two states at or before 0.02 s: fewer than the history
    with pytest.raises(ValueError, match="ready"):
        live.observation(np.zeros(3), t=0.02)


def test_missing_names_what_of_the_ticks_instant_has_not_come():
    live = LiveSelectorInputs(SelectorObsConfig(history_length=2), control_dt=0.02)
    assert live.missing(0.0) == "/joint_states and /imu and /height_map"
    live.add_state(0.0, *_reading(0))
    live.set_height_map(np.full(91, 0.3), stamp=0.0)
    assert live.missing(0.0) == ""
    live.add_state(0.02, *_reading(1))
    assert live.missing(0.2) == "/joint_states and /imu and /height_map"
    live.add_state(0.2, *_reading(2))
    assert live.missing(0.2) == "/height_map"
    live.set_height_map(np.full(91, 0.3))  # no stamp: cannot be waited for
    assert live.missing(0.2) == ""


def test_time_going_back_restarts_the_history_and_drops_the_old_runs_height_map():
    live = LiveSelectorInputs(SelectorObsConfig(history_length=2))
    live.set_height_map(np.full(91, 0.3), stamp=10.0)
    for k in range(3):
        live.add_state(10.0 + 0.02 * k, *_reading(k))
    live.add_state(0.0, *_reading(5))  # a restarted sim
    assert live.count == 1 and live.height_map is None
    live.add_state(0.02, *_reading(6))
    assert live.missing(0.02) == "/height_map"
    live.set_height_map(np.full(91, 0.4), stamp=0.0)
    np.testing.assert_array_equal(live.observation(np.zeros(3), t=0.02)[:91], 0.4)
    live.set_height_map(np.full(91, 0.5), stamp=0.2)
    live.set_height_map(np.full(91, 0.6), stamp=0.0)  # restarted again: its height map came first
    np.testing.assert_array_equal(live.observation(np.zeros(3), t=0.02)[:91], 0.6)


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
