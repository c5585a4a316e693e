"""How closely each leg keeps the commanded contact schedule: the per-leg view behind the
feasibility map's mean contact error (section 4.3.1, threshold 0.3).

The mean contact error says that a gait is off its schedule, not how: a leg that takes an
extra step in its stance, a pair of legs that land together where the schedule staggers
them, or a whole gait that lands early all read the same. The functions here split it per
leg. ROS-free and training-free: evaluation, bag analysis and tests call them alike.

Shapes: T samples at a fixed step ``dt`` (s), 4 legs (FR, FL, RR, RL).
"""

from __future__ import annotations

import numpy as np

#: Contact changes shorter than this (s) are merged into the run around them: a foot that
#: grazes the ground for a few physics steps, or bounces off it on landing, has not taken a step.
MIN_RUN_S = 0.02

#: A joint counts as at its limit within this distance of it (rad).
LIMIT_MARGIN = 0.05


def debounce(contact: np.ndarray, min_samples: int) -> np.ndarray:
    """contact (T, 4) bool with every run of fewer than ``min_samples`` samples that lies
    between two other runs set to the value before it (so merged into the run before, which
    may itself have been merged); runs of ``min_samples`` or more stay; (T, 4) bool."""
    out = np.asarray(contact, bool).copy()
    if min_samples <= 1:
        return out
    for leg in range(out.shape[1]):
        c = out[:, leg]
        # Interior runs only: the first and last may be cut by the window, not short.
        for s, e in _interior_runs(c):
            if e - s < min_samples:
                c[s:e] = c[s - 1]
    return out


def _interior_runs(c: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of every run of equal values in a bool series but the first and the last
    (which the window may cut), in order; computed before any change to ``c``."""
    edges = np.flatnonzero(np.diff(c.astype(np.int8))) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(c)]])
    return [(int(s), int(e)) for s, e in zip(starts[1:-1], ends[1:-1], strict=True)]


def rising_edges(x: np.ndarray) -> np.ndarray:
    """Indices where a bool series turns on."""
    return np.flatnonzero(np.diff(x.astype(np.int8)) == 1) + 1


def leg_schedule(contact: np.ndarray, swing: np.ndarray, dt: float, frequency: float,
                 min_run_s: float = MIN_RUN_S) -> dict:
    """Per leg, how the feet kept the schedule; dict of (4,) lists.

    contact (T, 4): foot on the ground; swing (T, 4): the schedule's swing indicator C_i
    (eq. 19; 1 = the foot should be in the air); dt (s); frequency (Hz, gait period 1/f).

    - ``contact_error``: mean |contact - (1 - C_i)| (eq.: the paper's Fig. 8, per leg; raw contacts).
    - ``ground_share`` / ``scheduled_ground_share``: share of time on the ground, measured and commanded.
    - ``touchdowns_per_stride``: landings per gait period (1 when the leg steps once a stride);
      a foot already down at the first sample has not landed in the window, so a window of n
      periods may count one landing fewer (at most 1/n low).
    - ``touchdown_lag``: circular mean of the signed time from each scheduled landing to the
      landing nearest it, in gait periods in [-0.5, 0.5) (negative: early), so a leg half a
      period out of step reads about +-0.5 whatever its jitter; extra steps do not enter it;
      None without a landing (so the dict stays valid JSON).
    Landings are counted after ``debounce`` with ``min_run_s``.
    """
    contact = np.asarray(contact, bool)
    stance = ~np.asarray(swing, bool)
    if contact.shape != stance.shape or contact.ndim != 2:
        raise ValueError(f"contact {contact.shape} and swing {stance.shape} must be the same (T, legs) shape")
    if dt <= 0 or frequency <= 0:
        raise ValueError(f"dt ({dt}) and frequency ({frequency}) must be positive")
    clean = debounce(contact, int(round(min_run_s / dt)))
    strides = contact.shape[0] * dt * frequency
    out = {"contact_error": np.mean(contact != stance, axis=0).tolist(),
           "ground_share": np.mean(contact, axis=0).tolist(),
           "scheduled_ground_share": np.mean(stance, axis=0).tolist(),
           "touchdowns_per_stride": [], "touchdown_lag": []}
    for leg in range(contact.shape[1]):
        landed = rising_edges(clean[:, leg])
        planned = rising_edges(stance[:, leg])
        out["touchdowns_per_stride"].append(len(landed) / strides if strides > 0 else float("nan"))
        if len(landed) == 0 or len(planned) == 0:
            out["touchdown_lag"].append(None)
            continue
        nearest = landed[np.argmin(np.abs(planned[:, None] - landed[None, :]), axis=1)]
        lag = (nearest - planned) * dt * frequency
        mean = np.angle(np.mean(np.exp(2j * np.pi * lag))) / (2 * np.pi)  # in (-0.5, 0.5]
        out["touchdown_lag"].append(float(np.mod(mean + 0.5, 1.0) - 0.5))
    return out


def joint_limit_share(q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                      margin: float = LIMIT_MARGIN) -> list[float]:
    """Share of samples (T,) that each joint of q (T, J) spends within ``margin`` rad of a limit; (J,)."""
    q = np.asarray(q, float)
    near = (q <= np.asarray(lower) + margin) | (q >= np.asarray(upper) - margin)
    return np.mean(near, axis=0).tolist()


def target_beyond_range(target: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> dict:
    """How far the policy asks past the joint range: ``target`` (K, J) rad the PD targets it asked
    for, before any clip (default pose + action scale x action). Returns (J,) lists ``share``, the
    share of ticks whose target lies outside [lower, upper], and ``max_rad``, the farthest (rad)
    any target lay outside (0 where none did)."""
    target = np.asarray(target, float)
    over = np.maximum(np.asarray(lower) - target, target - np.asarray(upper))
    return {"share": np.mean(over > 0, axis=0).tolist(),
            "max_rad": np.maximum(over.max(axis=0, initial=0.0), 0.0).tolist()}


def heading_frame(points: np.ndarray, base_pos: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World points (T, L, 3) m as offsets from the trunk origin base_pos (T, 3), turned by
    -yaw (T,) rad about z: x forward along the trunk's heading, y left, z up (not pitched
    with the trunk, so a foot planted on the ground moves backwards at the ground speed)."""
    rel = np.asarray(points, float) - np.asarray(base_pos, float)[:, None, :]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    out = rel.copy()
    out[..., 0] = c * rel[..., 0] + s * rel[..., 1]
    out[..., 1] = -s * rel[..., 0] + c * rel[..., 1]
    return out


def _runs(c: np.ndarray, value: bool) -> list[tuple[int, int]]:
    """[start, end) of the complete runs of ``value`` in a bool series (runs cut by the window left out)."""
    return [(s, e) for s, e in _interior_runs(c) if bool(c[s]) == value]


def stride_geometry(foot: np.ndarray, contact: np.ndarray, dt: float, min_run_s: float = MIN_RUN_S) -> dict:
    """Where each foot lands and lifts off, and how far and high it travels; dict of (4,) lists.

    foot (T, 4, 3): foot positions in the heading frame (``heading_frame``; m, x forward of
    the trunk origin, z up from it); contact (T, 4) bool; dt (s). Over the complete stances
    and swings after ``debounce`` with ``min_run_s``, per leg (None where a leg has none):

    - ``touchdown_x`` / ``liftoff_x``: mean foot x at the first / last sample of a stance (m);
    - ``stance_sweep``: mean of touchdown x - liftoff x over each stance (m): how far the
      trunk moves over a planted foot, forward speed times stance time;
    - ``stance_s`` / ``swing_s``: mean stance / swing duration (s);
    - ``swing_reach``: mean liftoff-to-touchdown change of x (m, relative to the trunk);
    - ``swing_height``: mean of the highest foot z in a swing above its lift-off z (m).
    """
    foot = np.asarray(foot, float)
    contact = np.asarray(contact, bool)
    if foot.ndim != 3 or foot.shape[2] != 3 or foot.shape[:2] != contact.shape:
        raise ValueError(f"foot {foot.shape} must be (T, legs, 3) for contact {contact.shape}")
    if dt <= 0:
        raise ValueError(f"dt ({dt}) must be positive")
    clean = debounce(contact, int(round(min_run_s / dt)))
    keys = ("touchdown_x", "liftoff_x", "stance_sweep", "stance_s", "swing_s", "swing_reach", "swing_height")
    out = {k: [] for k in keys}

    def mean(xs):
        return float(np.mean(xs)) if len(xs) else None

    for leg in range(contact.shape[1]):
        x, z = foot[:, leg, 0], foot[:, leg, 2]
        stances, swings = _runs(clean[:, leg], True), _runs(clean[:, leg], False)
        out["touchdown_x"].append(mean([x[s] for s, _ in stances]))
        out["liftoff_x"].append(mean([x[e - 1] for _, e in stances]))
        out["stance_sweep"].append(mean([x[s] - x[e - 1] for s, e in stances]))
        out["stance_s"].append(mean([(e - s) * dt for s, e in stances]))
        out["swing_s"].append(mean([(e - s) * dt for s, e in swings]))
        # A swing runs from the sample after lift-off to the one before landing.
        out["swing_reach"].append(mean([x[e] - x[s - 1] for s, e in swings]))
        out["swing_height"].append(mean([z[s:e].max() - z[s - 1] for s, e in swings]))
    return out


def phase_profile(clock: np.ndarray, signals: dict, bins: int = 20) -> dict:
    """Stride-averaged signals: each (T,) or (T, k) series averaged over the samples whose
    gait clock (T,) in [0, 1) falls in each of ``bins`` equal bins; returns ``phase`` (bins,)
    bin centres and, per name, a (bins,) or (bins, k) list (None in a bin without samples)."""
    clock = np.mod(np.asarray(clock, float), 1.0)
    if bins < 1:
        raise ValueError(f"bins ({bins}) must be at least 1")
    idx = np.minimum((clock * bins).astype(int), bins - 1)
    out = {"phase": ((np.arange(bins) + 0.5) / bins).tolist()}
    for name, val in signals.items():
        val = np.asarray(val, float)
        if val.shape[0] != clock.shape[0]:
            raise ValueError(f"{name}: {val.shape[0]} samples for {clock.shape[0]} clock samples")
        rows = []
        for b in range(bins):
            sel = val[idx == b]
            rows.append(np.mean(sel, axis=0).tolist() if len(sel) else None)
        out[name] = rows
    return out
