"""Bad input at scale (hypothesis): every codec and validator gives a clear error or a clean value, never a crash.

Each property runs ``max_examples`` random cases (see the settings); docs/experiments/
2026-12-15-reliability-faults.md reports the counts.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from multigait_control.core.commands import CommandFilter, CommandLimits, StampedCommands, validate_command
from multigait_msgs_py.codec import (
    GAIT_SEGMENTS,
    CodecError,
    GaitCommand,
    decode_gait_command,
    decode_segments,
    encode_gait_command,
)

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
labels = st.lists(st.sampled_from(["weights", "phase_offset", "duty_cycle", "period", "x", ""]), max_size=6)
sizes = st.lists(st.integers(-3, 20), max_size=6)
data = st.lists(floats, max_size=40)
MANY = settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@MANY
@given(labels, sizes, data)
def test_decode_gait_command_rejects_or_returns_a_valid_command(lab, siz, dat):
    try:
        cmd = decode_gait_command(lab, siz, dat)
    except CodecError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    w = np.asarray(cmd.weights)
    assert w.shape == (3,) and np.all(w >= 0) and math.isclose(w.sum(), 1.0, abs_tol=1e-3)
    assert np.all(np.isfinite(cmd.theta)) and np.all(cmd.theta[8:] > 0)
    assert np.all((cmd.theta[4:8] > 0) & (cmd.theta[4:8] < 1))


@MANY
@given(st.lists(floats, min_size=19, max_size=19))
def test_well_laid_out_gait_commands_with_any_values(values):
    lab = [n for n, _ in GAIT_SEGMENTS]
    siz = [s for _, s in GAIT_SEGMENTS]
    try:
        cmd = decode_gait_command(lab, siz, values)
    except CodecError:
        return
    again = decode_gait_command(*encode_gait_command(cmd))  # a valid command survives its round trip
    np.testing.assert_allclose(again.theta, cmd.theta, rtol=1e-6)


@MANY
@given(labels, sizes, data)
def test_decode_segments_never_crashes(lab, siz, dat):
    try:
        out = decode_segments(lab, siz, dat, (("phase_offset", 4), ("period", 4)))
    except CodecError:
        return
    assert [len(v) for v in out.values()] == [4, 4]


@MANY
@given(floats, floats, floats)
def test_command_validation_rejects_non_finite_and_clamps_the_rest(vx, vy, wz):
    limits = CommandLimits()
    cmd, why = validate_command(limits, vx, vy, wz)
    if not all(np.isfinite([vx, vy, wz])):
        assert cmd is None and "rejected" in why
        return
    assert limits.vx[0] <= cmd[0] <= limits.vx[1] and limits.wz[0] <= cmd[2] <= limits.wz[1]
    assert limits.vy[0] <= cmd[1] <= limits.vy[1]


@MANY
@given(st.lists(st.tuples(floats, floats, floats, floats, st.floats(0, 100)), max_size=30))
def test_command_filter_keeps_the_last_valid_command(updates):
    f = CommandFilter()
    last_valid = np.zeros(3)
    now = 0.0
    for vx, vy, wz, _stamp, dt in updates:
        now += dt
        ok, _ = f.update(vx, vy, wz, now)
        cur = f.current(now)
        assert np.all(np.isfinite(cur))
        if ok:
            last_valid = validate_command(f.limits, vx, vy, wz)[0]
        elif not f.stale(now):
            np.testing.assert_allclose(cur, last_valid)


@MANY
@given(st.lists(st.tuples(floats, floats, floats, floats), max_size=40), floats)
def test_stamped_commands_take_only_finite_stamps_and_values(entries, t):
    s = StampedCommands()
    for stamp, vx, vy, wz in entries:
        ok, why = s.add(stamp, vx, vy, wz)
        assert ok == (np.isfinite(stamp) and stamp >= 0 and all(np.isfinite([vx, vy, wz]))), why
    stamps = [e[0] for e in s.entries]
    assert stamps == sorted(stamps)
    if np.isfinite(t):
        c = s.at(t)
        assert c is None or np.all(np.isfinite(c))


def test_gait_command_for_gait_rejects_unknown_names():
    with pytest.raises(ValueError, match="unknown gait 'canter'"):
        GaitCommand.for_gait("canter")
