"""Per-leg schedule fidelity on hand-made contact traces."""

import numpy as np
import pytest

from multigait_control.core.gait_fidelity import (
    debounce,
    heading_frame,
    joint_limit_share,
    leg_schedule,
    phase_profile,
    stride_geometry,
    target_beyond_range,
)

DT = 0.001
F = 2.0  # Hz: a 500-sample period


def schedule(periods: int, stance_from: float = 0.0, stance_share: float = 0.5) -> np.ndarray:
    """(T,) swing indicator for one leg: stance from ``stance_from`` of each period on."""
    t = np.arange(int(periods / F / DT)) * DT * F
    return ~(np.mod(t - stance_from, 1.0) < stance_share)


def legs(*cols: np.ndarray) -> np.ndarray:
    return np.stack(cols, axis=1)


def test_a_leg_on_schedule_scores_zero_error_one_step_and_no_lag():
    sw = schedule(4, stance_from=0.25)
    r = leg_schedule(legs(~sw), legs(sw), DT, F)
    assert r["contact_error"] == [0.0]
    assert r["touchdowns_per_stride"][0] == pytest.approx(1.0)
    assert r["touchdown_lag"] == [0.0]
    assert r["ground_share"][0] == pytest.approx(0.5)


def test_an_extra_step_in_stance_counts_as_a_second_landing():
    sw = schedule(4, stance_from=0.25)
    c = ~sw
    for k in range(4):  # lift off for 60 ms in the middle of each stance
        mid = int((k + 0.5) / F / DT)
        c[mid:mid + 60] = False
    r = leg_schedule(legs(c), legs(sw), DT, F)
    assert r["touchdowns_per_stride"][0] == pytest.approx(2.0)
    assert r["contact_error"][0] == pytest.approx(240 / 2000)
    assert r["touchdown_lag"] == [0.0]  # the scheduled landings were on time


def test_an_early_leg_has_a_negative_lag_in_periods():
    sw = schedule(6, stance_from=0.3)
    c = ~schedule(6, stance_from=0.2)  # lands a tenth of a period early, every stride
    r = leg_schedule(legs(c), legs(sw), DT, F)
    assert r["touchdown_lag"][0] == pytest.approx(-0.1, abs=1e-3)
    assert r["contact_error"][0] == pytest.approx(0.2, abs=1e-3)


def test_lag_wraps_at_half_a_period():
    sw = schedule(6, stance_from=0.1)
    c = ~schedule(6, stance_from=0.7)  # 0.6 late is 0.4 early
    r = leg_schedule(legs(c), legs(sw), DT, F)
    assert r["touchdown_lag"][0] == pytest.approx(-0.4, abs=1e-3)


def test_a_leg_half_a_period_out_of_step_reads_half_a_period_whatever_its_jitter():
    sw = schedule(8, stance_from=0.0)
    c = np.zeros_like(sw)
    for k in range(8):  # lands 0.49 or 0.51 of a period after its scheduled landing, alternately
        start = int((k + (0.49 if k % 2 else 0.51)) / F / DT)
        c[start:start + 250] = True
    r = leg_schedule(legs(c), legs(sw), DT, F)
    assert abs(r["touchdown_lag"][0]) == pytest.approx(0.5, abs=0.02)
    assert r["contact_error"][0] > 0.9


def test_a_bounce_on_landing_is_not_a_step():
    sw = schedule(4, stance_from=0.25)
    c = ~sw
    for k in range(4):
        land = int((k + 0.25) / F / DT)
        c[land + 5:land + 9] = False  # 4 ms in the air just after touchdown
    assert leg_schedule(legs(c), legs(sw), DT, F)["touchdowns_per_stride"][0] == pytest.approx(1.0)
    assert leg_schedule(legs(c), legs(sw), DT, F, min_run_s=0.0)["touchdowns_per_stride"][0] == pytest.approx(2.0)


def test_a_leg_that_never_lands_has_no_lag():
    sw = schedule(2)
    r = leg_schedule(legs(np.zeros_like(sw)), legs(sw), DT, F)
    assert r["touchdowns_per_stride"] == [0.0] and r["touchdown_lag"] == [None]


def test_legs_are_reported_separately():
    sw = schedule(4, stance_from=0.25)
    good, shifted = ~sw, ~schedule(4, stance_from=0.35)
    r = leg_schedule(legs(good, shifted), legs(sw, sw), DT, F)
    assert r["touchdown_lag"][0] == 0.0 and r["touchdown_lag"][1] == pytest.approx(0.1, abs=1e-3)


def test_debounce_keeps_the_window_edges_and_long_runs():
    c = np.array([0, 1, 1, 1, 0, 1, 1, 1, 1, 0, 0, 0, 1], bool)[:, None]
    assert debounce(c, 2)[:, 0].tolist() == [0, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 1]
    # a run of exactly min_samples stays
    c = np.array([1, 1, 1, 0, 0, 1, 1, 1], bool)[:, None]
    assert debounce(c, 2)[:, 0].tolist() == c[:, 0].tolist()


def test_bad_shapes_and_steps_are_refused():
    with pytest.raises(ValueError, match="same"):
        leg_schedule(np.zeros((10, 4), bool), np.zeros((10, 3), bool), DT, F)
    with pytest.raises(ValueError, match="positive"):
        leg_schedule(np.zeros((10, 4), bool), np.zeros((10, 4), bool), 0.0, F)


def test_joint_limit_share():
    q = np.array([[0.0, 1.0], [0.98, 1.0], [-0.97, 0.5]])
    share = joint_limit_share(q, np.array([-1.0, 0.0]), np.array([1.0, 1.0]), margin=0.05)
    assert share == pytest.approx([2 / 3, 2 / 3])


def test_target_beyond_range_counts_ticks_and_the_farthest_ask():
    # Joint 0 asks past its lower bound once by 0.3 rad and past its upper once by 0.1; joint 1
    # stays inside (its bound itself is not past it).
    target = np.array([[-1.3, 0.0], [0.2, 1.0], [1.1, 0.5], [0.0, 0.9]])
    out = target_beyond_range(target, np.array([-1.0, 0.0]), np.array([1.0, 1.0]))
    assert out["share"] == pytest.approx([0.5, 0.0])
    assert out["max_rad"] == pytest.approx([0.3, 0.0])


def test_heading_frame_turns_by_yaw_only():
    base = np.array([[1.0, 2.0, 0.3]])
    foot = np.array([[[1.0, 3.0, 0.0]]])  # 1 m to the world's +y of the trunk
    out = heading_frame(foot, base, np.array([np.pi / 2]))  # trunk facing +y
    assert out[0, 0] == pytest.approx([1.0, 0.0, -0.3])


def planted_foot_trace(periods: int, speed: float, stance_share: float, lift: float):
    """One leg, steady gait at 2 Hz: planted in stance (moves back at ``speed`` m/s relative to the
    trunk), swung forward in the air on a half-sine of height ``lift``; (T, 1, 3), (T, 1)."""
    t = np.arange(int(periods / F / DT)) * DT
    u = np.mod(t * F, 1.0)
    stance = u < stance_share
    ts, tw = stance_share / F, (1 - stance_share) / F
    sweep = speed * ts
    x = np.where(stance, sweep / 2 - speed * u / F,
                 -sweep / 2 + sweep * (u - stance_share) / (1 - stance_share))
    z = np.where(stance, -0.3, -0.3 + lift * np.sin(np.pi * (u - stance_share) / (1 - stance_share)))
    foot = np.stack([x, np.zeros_like(x), z], axis=1)[:, None, :]
    return foot, stance[:, None], sweep, ts, tw


def test_stride_geometry_of_a_steady_step():
    foot, contact, sweep, ts, tw = planted_foot_trace(4, 0.8, 0.6, 0.08)
    g = stride_geometry(foot, contact, DT)
    assert g["stance_sweep"][0] == pytest.approx(sweep, abs=0.002)
    assert g["touchdown_x"][0] == pytest.approx(sweep / 2, abs=0.001)
    assert g["liftoff_x"][0] == pytest.approx(-sweep / 2, abs=0.002)
    assert g["stance_s"][0] == pytest.approx(ts, abs=DT)
    assert g["swing_s"][0] == pytest.approx(tw, abs=DT)
    assert g["swing_reach"][0] == pytest.approx(sweep, abs=0.003)
    assert g["swing_height"][0] == pytest.approx(0.08, abs=0.001)


def test_stride_geometry_of_a_foot_that_never_lifts_is_none():
    foot = np.zeros((1000, 1, 3))
    g = stride_geometry(foot, np.ones((1000, 1), bool), DT)
    assert g["stance_sweep"] == [None] and g["swing_height"] == [None]
    with pytest.raises(ValueError):
        stride_geometry(np.zeros((10, 2, 3)), np.ones((10, 1), bool), DT)


def test_phase_profile_bins_by_the_clock():
    clock = np.mod(np.arange(2000) * DT * F, 1.0)
    prof = phase_profile(clock, {"up": clock < 0.5, "pair": np.stack([clock, 2 * clock], 1)}, bins=4)
    assert prof["phase"] == [0.125, 0.375, 0.625, 0.875]
    assert prof["up"] == [1.0, 1.0, 0.0, 0.0]
    assert prof["pair"][1] == pytest.approx([0.375, 0.75], abs=0.003)  # bin means of 1 ms samples
    empty = phase_profile(np.zeros(3), {"x": np.ones(3)}, bins=2)
    assert empty["x"] == [1.0, None]
    with pytest.raises(ValueError):
        phase_profile(np.zeros(3), {"x": np.ones(4)})
