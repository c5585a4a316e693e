"""The periodic gait schedule, Raibert footsteps and swing-foot trajectories of the convex MPC.

Phase convention (the usual duty-factor one, not the paper's eq. 9): a leg's phase
phi = ((t - t0) / T + offset) mod 1 in [0, 1); the foot is on the ground for phi < duty
and swings for the rest, its swing progress s = (phi - duty) / (1 - duty) running 0 to 1.
"""

from __future__ import annotations

import numpy as np

from multigait_msgs_py.robot import GRAVITY


class GaitSchedule:
    """A fixed periodic contact schedule (period T s, duty factor, per-leg offsets) from t0 s."""

    def __init__(self, period: float, duty: float, offsets, t0: float = 0.0):
        self.period, self.duty = float(period), float(duty)
        self.offsets = np.asarray(offsets, float)
        self.t0 = float(t0)

    @property
    def stance_time(self) -> float:
        return self.duty * self.period

    @property
    def swing_time(self) -> float:
        return (1.0 - self.duty) * self.period

    def phase(self, t) -> np.ndarray:
        """Phases (..., 4) in [0, 1) at times t (...,) s."""
        t = np.asarray(t, float)
        return np.mod((t[..., None] - self.t0) / self.period + self.offsets, 1.0)

    def contact(self, t) -> np.ndarray:
        """(..., 4) True where the schedule has the foot on the ground; always True before t0."""
        t = np.asarray(t, float)
        return (self.phase(t) < self.duty) | (t[..., None] < self.t0)

    def swing_progress(self, t: float) -> np.ndarray:
        """(4,) swing progress in [0, 1] (0 for a stance foot)."""
        ph = self.phase(t)
        return np.where(ph < self.duty, 0.0, (ph - self.duty) / (1.0 - self.duty))

    def horizon(self, t: float, n: int, dt: float) -> np.ndarray:
        """Contact table (n, 4) at the prediction steps' starts t, t + dt, ..."""
        return self.contact(t + dt * np.arange(n))


def raibert_footstep(hip_xy: np.ndarray, v_xy: np.ndarray, v_cmd_xy: np.ndarray, yaw_rate_cmd: float,
                     time_to_touchdown: float, stance_time: float, height: float, gain: float,
                     max_step: float) -> np.ndarray:
    """Footstep (2,) m, world, for a foot landing ``time_to_touchdown`` s from now.

    hip_xy (2,): the point under the thigh joint now; v_xy, v_cmd_xy (2,): the trunk's velocity
    and the commanded one (m/s, world). The hip is carried to touchdown at the commanded
    velocity; the foot goes half a stance ahead of it (the neutral point) plus Raibert's
    feedback ``gain`` (v - v_cmd) and the turn's centrifugal term (h / 2 g) v x omega_cmd;
    the offset from the hip is bounded by ``max_step`` m per axis.
    """
    v = np.asarray(v_xy, float)
    vc = np.asarray(v_cmd_xy, float)
    hip_td = np.asarray(hip_xy, float) + v * time_to_touchdown
    centrifugal = 0.5 * height / GRAVITY * np.array([v[1] * yaw_rate_cmd, -v[0] * yaw_rate_cmd])
    offset = v * 0.5 * stance_time + gain * (v - vc) + centrifugal
    return hip_td + np.clip(offset, -max_step, max_step)


def swing_reference(p0: np.ndarray, pf: np.ndarray, s: float, swing_time: float, height: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Swing-foot position and velocity (3,) each (m, m/s), world, at progress s in [0, 1].

    Horizontally a smooth step from lift-off p0 to footstep pf; vertically a smooth step up by
    ``height`` over the first half and down to pf's height over the second, so the foot
    leaves and lands with zero vertical velocity.
    """
    s = min(max(float(s), 0.0), 1.0)
    p0, pf = np.asarray(p0, float), np.asarray(pf, float)
    blend, rate = 3 * s * s - 2 * s ** 3, 6 * s * (1 - s) / swing_time
    pos = p0 + (pf - p0) * blend
    vel = (pf - p0) * rate
    top = max(p0[2], pf[2]) + height
    h = 2 * s if s < 0.5 else 2 * s - 1
    hb, hr = 3 * h * h - 2 * h ** 3, 6 * h * (1 - h) * 2 / swing_time
    z0, z1 = (p0[2], top) if s < 0.5 else (top, pf[2])
    pos[2] = z0 + (z1 - z0) * hb
    vel[2] = (z1 - z0) * hr
    return pos, vel
