"""CommandTiming: delays and missed control periods on hand-made sequences."""

import pytest

from multigait_sim.timing import CommandTiming


def test_a_command_every_period_on_time_misses_nothing():
    t = CommandTiming(0.02)
    for k in range(5):
        t.on_command(0.02 * k + 0.003, 0.02 * k)
        t.on_boundary()
    w = t.take()
    assert (w.periods, w.missed, w.commands, w.late) == (5, 0, 5, 0)
    assert w.delay_max_s == pytest.approx(0.003)
    assert w.delay_mean_s == pytest.approx(0.003)


def test_a_stalled_policy_misses_periods_and_its_next_command_is_late():
    t = CommandTiming(0.02)
    t.on_command(0.002, 0.0)
    t.on_boundary()          # 0.02: answered
    t.on_boundary()          # 0.04: nothing
    t.on_boundary()          # 0.06: nothing
    t.on_command(0.065, 0.02)  # the answer to the 0.02 state, 45 ms late
    t.on_boundary()
    w = t.take()
    assert (w.periods, w.missed, w.commands, w.late) == (4, 2, 2, 1)
    assert w.delay_max_s == pytest.approx(0.045)


def test_periods_before_the_first_command_are_not_counted():
    t = CommandTiming(0.02)
    t.on_boundary()
    t.on_boundary()
    assert t.take().periods == 0


def test_take_starts_a_new_window_and_the_totals_keep_counting():
    t = CommandTiming(0.02)
    t.on_command(0.001, 0.0)
    t.on_boundary()
    t.on_boundary()
    assert t.take().missed == 1
    t.on_command(0.021, 0.02)
    t.on_boundary()
    w = t.take()
    assert (w.periods, w.missed) == (1, 0)
    assert (t.total.periods, t.total.missed, t.total.commands) == (3, 1, 2)


def test_a_stamp_from_an_old_timeline_counts_as_no_delay():
    t = CommandTiming(0.02)
    t.on_command(0.001, 12.5)  # the sim restarted at t = 0; the command answered t = 12.5
    assert t.take().delay_max_s == 0.0


def test_a_bad_period_is_refused():
    with pytest.raises(ValueError):
        CommandTiming(0.0)
