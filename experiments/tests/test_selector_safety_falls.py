"""experiments.selector_safety_falls: each fall is traced back to the command jump before it."""

import numpy as np

from experiments import selector_safety_falls as S


def test_a_fall_is_reported_with_the_jump_and_the_gaits_before_it():
    steps, dt = 10, 0.1
    cmd = np.zeros((steps, 2))
    cmd[:, 0] = [0.2] * 3 + [2.0] * 7  # robot 0: jumps at step 3 from a walk, trots, gallops, falls at 8
    cmd[:, 1] = 0.5                   # robot 1: never jumps, never falls
    gait = np.zeros((steps, 2), int)
    gait[:, 0] = [0, 0, 0, 0, 1, 1, 2, 2, 2, 2]
    gait[:, 1] = 1
    freq = np.where(gait == 0, 0.8, np.where(gait == 1, 1.8, 2.6))
    speed = np.full((steps, 2), 0.4)
    fell = np.zeros((steps, 2), bool)
    fell[8, 0] = True
    (f,) = S.trace_falls(cmd, gait, freq, speed, fell, dt)
    assert f["robot"] == 0 and f["t_s"] == 0.8 and f["jump_from"] == 0.2 and f["jump_to"] == 2.0
    assert f["since_jump_s"] == 0.5 and f["gait_at_jump"] == "walk 0.80" and f["gait_at_fall"] == "gallop 2.60"
    assert f["switches_since_jump"] == [[0.1, "walk", "trot"], [0.3, "trot", "gallop"]]
    assert f["speed_at_fall"] == 0.4
    fell[8, 0], fell[2, 1] = False, True  # a fall before any jump: no jump to name
    (g,) = S.trace_falls(cmd, gait, freq, speed, fell, dt)
    assert g["robot"] == 1 and g["jump_from"] is None and g["since_jump_s"] == 0.2 and g["switches_since_jump"] == []
