import numpy as np
import pytest

from multigait_control.core.selection import (
    DecisionFilter,
    DecisionFilterConfig,
    GuardedFsm,
    SpeedWindow,
    fixed_select,
    fsm_select,
)


@pytest.mark.parametrize(
    "speed, gait, freq",
    [
        (0.0, "walk", 0.8), (0.37, "walk", 0.8), (0.38, "trot", 1.2), (0.849, "trot", 1.2),
        (0.85, "gallop", 2.4), (1.99, "gallop", 2.4), (2.0, "gallop", 3.2), (2.99, "gallop", 3.2),
        (5.0, "gallop", 3.2), (-0.5, "trot", 1.2),
    ],
)
def test_fsm_is_table5(speed, gait, freq):
    cmd = fsm_select(speed)
    assert cmd.active_gait == gait
    assert cmd.frequency == pytest.approx(freq)
    np.testing.assert_array_equal(cmd.weights, np.eye(3)[["walk", "trot", "gallop"].index(gait)])


def test_fixed_mode_uses_table4_and_given_frequency():
    cmd = fixed_select("gallop", 2.0)
    np.testing.assert_allclose(cmd.theta[0:4], [0, 1.6 * np.pi, 0.8 * np.pi, 0.4 * np.pi])
    np.testing.assert_allclose(cmd.theta[8:12], 0.5)
    assert fixed_select("walk", 0.0).frequency == pytest.approx(0.8)
    with pytest.raises(ValueError, match="unknown gait"):
        fixed_select("canter", 1.0)


def _gf(cmd):
    return cmd.active_gait, cmd.frequency


def _fsm_at(gait, freq, guard=True):
    from multigait_msgs_py.codec import GaitCommand

    fsm = GuardedFsm(guard)
    fsm.current = GaitCommand.for_gait(gait, freq)
    return fsm


def test_guarded_fsm_waits_for_the_robot_to_slow_then_hands_it_down():
    # stepped down to 0.7 m/s while the robot still runs 1.4: the gallop stays ...
    fsm = _fsm_at("gallop", 2.4)
    assert _gf(fsm.select(0.0, 0.7, measured=1.4)) == ("gallop", 2.4)
    assert fsm.waiting_since == 0.0
    assert _gf(fsm.select(0.2, 0.7, measured=1.0)) == ("gallop", 2.4)
    # ... until it is in the trot's row
    assert _gf(fsm.select(0.4, 0.7, measured=0.8)) == ("trot", 1.2)
    assert fsm.waiting_since is None
    # a gallop at 3.2 Hz slowing under 2.0 m/s goes to its 2.4 Hz row while it waits
    fsm = _fsm_at("gallop", 3.2)
    assert _gf(fsm.select(0.0, 0.2, measured=2.3)) == ("gallop", 3.2)
    assert _gf(fsm.select(0.2, 0.2, measured=1.5)) == ("gallop", 2.4)
    assert _gf(fsm.select(0.4, 0.2, measured=0.6)) == ("trot", 1.2)
    # trot -> walk the same way: the trot stays while the robot runs 0.38 m/s or more
    assert _gf(fsm.select(0.6, 0.2, measured=0.5)) == ("trot", 1.2)
    assert _gf(fsm.select(0.8, 0.2, measured=0.3)) == ("walk", 0.8)
    assert _gf(fsm.select(1.0, 0.2, measured=0.6)) == ("walk", 0.8)  # never back up on the measurement


def test_guarded_fsm_hands_a_settled_fast_robot_to_the_faster_frequency_after_the_wait():
    # a gallop that settles above the trot's row (1.05 m/s at a 0.7 m/s command)
    fsm = _fsm_at("gallop", 2.4)
    for k in range(10):
        assert _gf(fsm.select(0.2 * k, 0.7, measured=1.05)) == ("gallop", 2.4)
    assert _gf(fsm.select(2.0, 0.7, measured=1.05)) == ("trot", 2.4)  # GUARD_MAX_HOLD_S
    assert _gf(fsm.select(2.2, 0.7, measured=0.95)) == ("trot", 2.4)  # above the row: stays fast
    assert _gf(fsm.select(2.4, 0.7, measured=0.8)) == ("trot", 1.2)
    # to the walk after the wait: walk 1.6 Hz, then 0.8 Hz in its row
    fsm = _fsm_at("trot", 1.2)
    for k in range(10):
        assert _gf(fsm.select(0.2 * k, 0.2, measured=0.45)) == ("trot", 1.2)
    assert _gf(fsm.select(2.0, 0.2, measured=0.45)) == ("walk", 1.6)
    assert _gf(fsm.select(2.2, 0.2, measured=0.3)) == ("walk", 0.8)


def test_guarded_fsm_is_table5_where_the_guard_has_nothing_to_do():
    # up: Table 5, whatever the measurement (a trot overshooting its command stays a trot)
    fsm = _fsm_at("trot", 1.2)
    assert _gf(fsm.select(0.0, 0.6, measured=1.1)) == ("trot", 1.2)
    assert _gf(fsm.select(0.2, 1.5, measured=0.6)) == ("gallop", 2.4)
    # between the rows of one gait: Table 5 (gallop 3.2 -> 2.4 Hz at once)
    assert _gf(_fsm_at("gallop", 3.2).select(0.0, 1.5, measured=2.6)) == ("gallop", 2.4)
    # no measurement, no current gait, a gait outside Table 5, or the guard off: Table 5
    assert _gf(_fsm_at("gallop", 2.4).select(0.0, 0.7, measured=None)) == ("trot", 1.2)
    assert _gf(GuardedFsm().select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)
    assert _gf(_fsm_at("trot", 1.8).select(0.0, 0.2, measured=1.4)) == ("walk", 0.8)
    assert _gf(_fsm_at("gallop", 2.4, guard=False).select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)
    # backwards: |v| as in Table 5
    assert _gf(_fsm_at("gallop", 2.4).select(0.0, -0.7, measured=-1.4)) == ("gallop", 2.4)
    # time going back (a restarted sim) starts over
    fsm = _fsm_at("gallop", 2.4)
    assert _gf(fsm.select(5.0, 0.7, measured=1.4)) == ("gallop", 2.4)
    assert _gf(fsm.select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)


def test_speed_window_covers_a_stamp_once_its_samples_reach_a_window_back():
    w = SpeedWindow(0.5)
    assert not w.covers(1.0)
    for t in (0.7, 0.8, 0.9, 1.0):
        w.add(t, 0.3)
    assert not w.covers(1.0)  # the few samples of a listener that just started
    w = SpeedWindow(0.5)
    for t in (0.5, 0.7, 1.0):
        w.add(t, 0.3)
    assert w.covers(1.0) and not w.covers(0.9)


def test_speed_window_means_the_last_half_second_up_to_a_stamp():
    w = SpeedWindow(0.5)
    assert w.mean(1.0) is None and w.latest is None
    for k in range(51):  # 0 .. 1.0 s at 50 Hz, speed = stamp
        w.add(k * 0.02, k * 0.02)
    assert w.latest == pytest.approx(1.0)
    # (0.48, 0.98]: 0.5 .. 0.98
    assert w.mean(0.98) == pytest.approx(np.mean(np.arange(25, 50) * 0.02))
    assert w.mean(5.0) is None  # nothing within the window: stale
    w.add(0.3, float("nan"))  # ignored, not taken for a restart
    assert w.latest == pytest.approx(1.0)
    w.add(0.0, 0.7)  # time went back over 0.5 s: a restarted sim
    assert w.mean(0.0) == pytest.approx(0.7)


def _out(logits, freqs=(0.8, 1.8, 2.6)):
    return np.array([*logits, *freqs], float)


def test_decision_filter_off_is_the_arg_max_at_the_selectors_frequency():
    f = DecisionFilter(DecisionFilterConfig())
    for logits, freqs in [((0, 1, 0), (0.8, 1.5, 2.0)), ((3, 1, 0), (1.2, 1.5, 2.0)), ((0, 1, 1.01), (1, 1, 3.1))]:
        g, fr = f(_out(logits, freqs))
        assert g == int(np.argmax(logits)) and fr == freqs[g]


def test_decision_filter_holds_a_gait_for_its_dwell_and_until_the_margin_is_passed():
    f = DecisionFilter(DecisionFilterConfig(margin=1.0, min_dwell_s=0.6, period_s=0.2))  # 3 decisions
    assert f(_out((0, 5, 0)))[0] == 1
    assert f(_out((0, 0, 9)))[0] == 1  # 2nd decision: within the dwell, however large the lead
    assert f(_out((0, 0, 9)))[0] == 1  # 3rd
    assert f(_out((0, 0, 9)))[0] == 2  # held 3 decisions: the gallop takes over
    assert f(_out((0, 0, 0)))[0] == 2
    for _ in range(5):
        assert f(_out((0, 0.9, 0)))[0] == 2  # a lead of 0.9 is below the margin
    assert f(_out((0, 1.1, 0)))[0] == 1
    f.reset()
    assert f(_out((7, 0, 0)))[0] == 0  # after a reset the first decision is the arg-max


def test_decision_filter_smooths_the_frequency_within_a_gait_and_jumps_at_a_switch():
    f = DecisionFilter(DecisionFilterConfig(frequency_smoothing=0.25))
    assert f(_out((0, 1, 0), (0.8, 1.2, 2.0)))[1] == pytest.approx(1.2)
    assert f(_out((0, 1, 0), (0.8, 2.4, 2.0)))[1] == pytest.approx(1.5)
    assert f(_out((0, 1, 0), (0.8, 2.4, 2.0)))[1] == pytest.approx(1.725)
    g, fr = f(_out((0, 0, 1), (0.8, 2.4, 3.0)))
    assert (g, fr) == (2, pytest.approx(3.0))  # a new gait starts at the selector's frequency


@pytest.mark.parametrize("text", ["1:2", "a:b:c", "1:0:0", "-1:0:1", "0:-1:1", "0:0:1.5"])
def test_decision_filter_config_rejects_bad_values(text):
    with pytest.raises(ValueError, match="decision filter"):
        DecisionFilterConfig.parse(text)


def test_decision_filter_config_parses_its_label():
    c = DecisionFilterConfig(margin=0.5, min_dwell_s=1.0, frequency_smoothing=0.3)
    assert DecisionFilterConfig.parse(c.label) == c
    assert DecisionFilterConfig.parse("none") == DecisionFilterConfig()
