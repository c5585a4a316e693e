import numpy as np
import pytest

from multigait_control.core.phase import PhaseConfig, PhaseGenerator, phase_from_clock, swing_indicator
from multigait_msgs_py.gait_table import GAITS

DT = 0.001


def run(gait, seconds, freq=None):
    th = GAITS[gait].theta(freq)
    gen = PhaseGenerator(1, th)
    swings = []
    for _ in range(int(round(seconds / DT))):
        swings.append(gen.swing()[0])
        gen.step(DT, th)
    return np.array(swings)


@pytest.mark.parametrize("gait", ["walk", "trot", "gallop"])
def test_swing_fraction_equals_duty(gait):
    sw = run(gait, 10 * (1 / GAITS[gait].frequency))
    np.testing.assert_allclose(sw.mean(axis=0), GAITS[gait].duty, atol=0.005)


def test_piecewise_map_hand_values():
    # duty 0.25: a quarter of the period maps to [0, pi), the rest to [pi, 2 pi).
    phi = phase_from_clock(np.array([0.0, 0.125, 0.25, 0.625]), np.full(4, 0.25))
    np.testing.assert_allclose(phi, [0.0, np.pi / 2, np.pi, 1.5 * np.pi])
    np.testing.assert_array_equal(swing_indicator(phi), [1, 1, 0, 0])


def test_trot_diagonal_pairs_swing_together():
    sw = run("trot", 5.0)  # legs FR, FL, RR, RL
    np.testing.assert_array_equal(sw[:, 0], sw[:, 3])  # FR with RL
    np.testing.assert_array_equal(sw[:, 1], sw[:, 2])  # FL with RR
    assert np.all(sw[:, 0] != sw[:, 1])


def test_walk_swings_one_foot_at_a_time():
    sw = run("walk", 5.0)
    assert sw.sum(axis=1).max() == 1
    assert (sw.sum(axis=1) == 1).mean() > 0.99
    # Sequence: FR, FL, RL, RR? offsets 0, pi/2, 3pi/2, pi -> swing order by offset.
    starts = [np.flatnonzero(np.diff(sw[:, i]) > 0)[0] for i in range(4)]
    assert len(set(starts)) == 4


def test_phase_continuous_across_period_change():
    th1 = GAITS["trot"].theta(1.2)
    th2 = GAITS["trot"].theta(2.4)
    gen = PhaseGenerator(1, th1)
    prev = gen.signal()[0]
    max_jump = 0.0
    for k in range(3000):
        th = th1 if k < 1500 else th2
        gen.step(DT, th)
        sig = gen.signal()[0]
        max_jump = max(max_jump, np.abs(sig - prev).max())
        prev = sig
    # At 2.4 Hz and 1 ms steps the signal moves by at most 2*pi*2.4/0.5*1e-3 ~ 0.03 per step.
    assert max_jump < 0.04


def test_gait_change_moves_phase_in_bounded_steps():
    gen = PhaseGenerator(1, GAITS["walk"].theta(), PhaseConfig(offset_rate=2 * np.pi, duty_rate=2.0))
    prev = gen.signal()[0]
    jumps = []
    for _ in range(2000):
        gen.step(DT, GAITS["gallop"].theta())
        sig = gen.signal()[0]
        jumps.append(np.abs(sig - prev).max())
        prev = sig
    assert max(jumps) < 0.1
    np.testing.assert_allclose(gen.offset[0], GAITS["gallop"].theta()[0:4], atol=1e-6)
    np.testing.assert_allclose(gen.duty[0], 0.75)


def test_invalid_parameters_raise():
    gen = PhaseGenerator(1, GAITS["trot"].theta())
    bad = GAITS["trot"].theta()
    bad[9] = -1.0
    with pytest.raises(ValueError, match="positive"):
        gen.step(DT, bad)
