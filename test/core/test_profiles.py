"""The command profile as a stamped stream of control ticks (core.profiles.StampedSchedule)."""

import numpy as np
import pytest

from multigait_control.core.commands import StampedCommands
from multigait_control.core.profiles import DECAY, END_OF_STREAM, HOLD_AFTER_END, StampedSchedule, VelocityProfile


def test_stamped_schedule_covers_every_tick_ahead_of_the_clock_and_ends_standing():
    prof = VelocityProfile.from_dict({"segments": [{"hold": {"speed": 0.5, "duration": 0.1}},
                                                   {"ramp": {"from": 0.5, "to": 1.25, "duration": 0.2}}]})
    s = StampedSchedule(prof, start=0.04)
    first = s.due(0.0, 0.1)
    assert [round(t, 6) for t, _, _ in first] == [0.0, 0.02, 0.04, 0.06, 0.08, 0.1]
    assert [v for _, v, _ in first] == [0.0, 0.0, 0.5, 0.5, 0.5, 0.5]  # zero before the start
    again = s.due(0.05, 0.1)
    assert [round(t, 6) for t, _, _ in again] == [0.12, 0.14]  # only the new ticks, none twice
    rest = again + s.due(100.0, 0.0)
    assert s.done and rest[-1][0] == END_OF_STREAM and s.due(200.0, 0.0) == []
    t = np.array([e[0] for e in rest[:-1]])
    v = np.array([e[1] for e in rest[:-1]])
    assert np.all(np.diff(t) > 0) and v[-1] == 0.0  # a standing command on the grid, then the sentinel
    end = 0.04 + prof.duration
    held = v[(t > end + 1e-9) & (t <= end + HOLD_AFTER_END - 1e-9)]
    assert np.allclose(held, 1.25)  # holds after the last segment
    decaying = v[t > end + HOLD_AFTER_END + 1e-9]
    assert np.all(np.diff(decaying) <= 1e-12) and np.max(-np.diff(decaying)) <= DECAY * 0.02 + 1e-9
    # a consumer following the stream stands still after it (the sentinel only covers later ticks)
    cmds = StampedCommands()
    for stamp, vx, wz in first + rest:
        cmds.add(stamp, vx, 0.0, wz)
    assert cmds.at(50.0)[0] == 0.0 and cmds.covers(50.0, from_start=True)


def test_a_stream_expected_from_the_start_does_not_cover_ticks_before_its_first_stamp():
    c = StampedCommands()
    c.add(1.0, 0.3, 0.0, 0.0)
    assert c.covers(0.5) and not c.covers(0.5, from_start=True) and c.covers(1.0, from_start=True)
    assert c.at(0.5) is None and c.at(1.0)[0] == pytest.approx(0.3)
