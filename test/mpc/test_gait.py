"""The convex MPC's trot schedule, Raibert footsteps and swing trajectories."""

import numpy as np

from multigait_control.mpc.gait import GaitSchedule, raibert_footstep, swing_reference


def test_trot_pairs_diagonal_legs_and_keeps_the_duty_factor():
    g = GaitSchedule(0.3, 0.5, (0.0, 0.5, 0.5, 0.0), t0=1.0)
    t = 1.0 + np.arange(0, 3.0, 0.001)
    c = g.contact(t)
    assert np.array_equal(c[:, 0], c[:, 3]) and np.array_equal(c[:, 1], c[:, 2])
    assert not np.any(c[:, 0] & c[:, 1])
    np.testing.assert_allclose(c.mean(axis=0), 0.5, atol=0.01)
    assert g.contact(np.array(0.5)).all()  # all four down before t0
    assert g.horizon(1.0, 10, 0.03).shape == (10, 4)


def test_swing_reference_lifts_to_the_apex_and_lands_still():
    p0, pf = np.array([0.0, 0.0, 0.02]), np.array([0.2, 0.05, 0.02])
    start, v_start = swing_reference(p0, pf, 0.0, 0.15, 0.08)
    mid, _ = swing_reference(p0, pf, 0.5, 0.15, 0.08)
    end, v_end = swing_reference(p0, pf, 1.0, 0.15, 0.08)
    np.testing.assert_allclose(start, p0)
    np.testing.assert_allclose(end, pf)
    np.testing.assert_allclose(mid[2], 0.10)
    np.testing.assert_allclose(v_start, 0.0, atol=1e-12)
    np.testing.assert_allclose(v_end, 0.0, atol=1e-12)
    # the velocity is the path's derivative
    a, _ = swing_reference(p0, pf, 0.3, 0.15, 0.08)
    b, _ = swing_reference(p0, pf, 0.3 + 1e-6, 0.15, 0.08)
    _, v = swing_reference(p0, pf, 0.3, 0.15, 0.08)
    np.testing.assert_allclose((b - a) / (1e-6 * 0.15), v, rtol=1e-4)


def test_raibert_footstep_neutral_point_and_feedback():
    hip = np.array([1.0, 0.5])
    on_speed = raibert_footstep(hip, np.array([1.0, 0.0]), np.array([1.0, 0.0]), 0.0, 0.1, 0.15, 0.28, 0.03, 0.25)
    np.testing.assert_allclose(on_speed, hip + [1.0 * 0.1 + 1.0 * 0.075, 0.0])
    slow = raibert_footstep(hip, np.array([0.8, 0.0]), np.array([1.0, 0.0]), 0.0, 0.1, 0.15, 0.28, 0.03, 0.25)
    np.testing.assert_allclose(slow, hip + [0.8 * 0.1 + 0.8 * 0.075 - 0.03 * 0.2, 0.0])
    far = raibert_footstep(hip, np.array([9.0, 0.0]), np.array([9.0, 0.0]), 0.0, 0.0, 0.15, 0.28, 0.03, 0.25)
    np.testing.assert_allclose(far, hip + [0.25, 0.0])
