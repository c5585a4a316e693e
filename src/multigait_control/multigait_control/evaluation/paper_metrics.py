"""Section 4.2's metrics over batched per-step readings: pure numpy, no simulator.

``SweepStats`` accumulates one batch of constant-command trials step by step (RMSE, both CoT
readings, failure rate, contact-state error); ``TrialTracker`` times the TSR trials;
``core.metrics.joint_velocity_ratio`` is the safety figure. Units: m/s, W, s; arrays (n,) per environment.

The two CoT readings (DESIGN.md): ``cot`` = mean sum_j |q_dot_j tau_j| / (m g v), the summed
absolute joint powers of section 3.3.2's text, the project's CoT; ``cot_net`` = mean
|q_dot^T tau| / (m g v), eqs. 15 and 24 as printed, where one joint's negative power offsets
another's positive power at the same instant. v is the mean forward speed over the measured
steps, floored at metrics.COT_SPEED_FLOOR (energy per distance, metrics.mean_cot).
"""

from __future__ import annotations

import numpy as np

from multigait_control.core import metrics
from multigait_msgs_py import robot

#: Joint groups of the safety figure (Fig. 9a splits the hips out), indices into the 12 joints.
JOINT_GROUPS = {name: np.array([3 * leg + i for leg in range(len(robot.LEGS))])
                for i, name in enumerate(robot.JOINTS_PER_LEG)}


class SweepStats:
    """Per-environment sums over the measured steps of constant-command trials.

    ``update(ev, command, measure)``: ``ev`` the step's readings, {"lin_vel_b" (n, 3) m/s,
    "fell" (n,) bool, "contact" (n, 4) bool, "swing" (n, 4) expected swing (0/1; None for a
    controller without a schedule), "power_abs" (n,) W sum |q_dot tau|, "power_net" (n,) W
    |q_dot^T tau|, "mass" (n,) kg, and optionally "gait" (n,) the active gait's index};
    ``command`` (n,) the noiseless forward command (m/s); ``measure``: whether this step counts
    (the settling steps do not). A step on which a robot fell counts as a fall and is not
    measured. ``duration`` (s) divides the falls. Gait switches: measured steps whose gait
    differs from the robot's previous measured step's (a fall starts the count afresh).
    """

    def __init__(self, n: int):
        self.n = n
        self.falls = np.zeros(n)
        self.count = np.zeros(n)
        self.sq_err = np.zeros(n)
        self.speed = np.zeros(n)
        self.contact_err = np.zeros(n)
        self.contact_count = np.zeros(n)
        self.power_abs = np.zeros(n)
        self.power_net = np.zeros(n)
        self.mass = np.zeros(n)
        self.switches = np.zeros(n)
        self.prev_gait = np.full(n, -1)
        self.has_gait = False

    def update(self, ev: dict, command: np.ndarray, measure: bool = True) -> None:
        fell = np.asarray(ev["fell"], bool)
        self.falls += fell
        if not measure:
            return
        if ev.get("gait") is not None:
            g = np.asarray(ev["gait"], int)
            self.has_gait = True
            self.switches += (self.prev_gait >= 0) & (g != self.prev_gait) & ~fell
            self.prev_gait = np.where(fell, -1, g)
        ok = (~fell).astype(float)
        v = np.asarray(ev["lin_vel_b"])[:, 0]
        self.count += ok
        self.sq_err += ok * (v - command) ** 2
        self.speed += ok * v
        if ev.get("swing") is not None:
            stance = 1.0 - np.asarray(ev["swing"], float)
            self.contact_err += ok * np.mean(np.abs(np.asarray(ev["contact"], float) - stance), axis=1)
            self.contact_count += ok
        self.power_abs += ok * np.asarray(ev["power_abs"])
        self.power_net += ok * np.asarray(ev["power_net"])
        self.mass = np.asarray(ev["mass"], float)

    def result(self, duration: float) -> dict:
        """JSON-ready lists (n,): failure_rate (falls/s), tracking_rmse (m/s), contact_error
        (None without a schedule), cot, cot_net, mean_speed (m/s), gait_switches (count; None
        without gait readings)."""
        c = np.maximum(self.count, 1)
        mean_speed = self.speed / c
        mgv = np.maximum(self.mass, 1e-9) * metrics.GRAVITY * np.maximum(np.abs(mean_speed), metrics.COT_SPEED_FLOOR)
        contact = [None] * self.n if not self.contact_count.any() else \
            (self.contact_err / np.maximum(self.contact_count, 1)).tolist()
        return {"failure_rate": (self.falls / duration).tolist(), "tracking_rmse": np.sqrt(self.sq_err / c).tolist(),
                "contact_error": contact, "cot": (self.power_abs / c / mgv).tolist(),
                "cot_net": (self.power_net / c / mgv).tolist(), "mean_speed": mean_speed.tolist(),
                "measured_steps": self.count.astype(int).tolist(),
                "gait_switches": self.switches.astype(int).tolist() if self.has_gait else [None] * self.n}


class TrialTracker:
    """TSR trials: a trial succeeds when its robot's trunk x reaches ``finish_x`` (m) within
    ``limit_s`` without a fall before it; a fall or the time limit ends it as a failure.
    Whatever happens after a trial is decided (a fall past the line, the end of the course)
    is not counted. ``update(t, x, fell)``: time (s) of the step's end, trunk x (n,), falls (n,)."""

    def __init__(self, finish_x: np.ndarray, limit_s: float):
        self.finish_x = np.asarray(finish_x, float)
        self.limit_s = limit_s
        n = len(self.finish_x)
        self.crossed_at = np.full(n, np.nan)
        self.fell_at = np.full(n, np.nan)

    @property
    def decided(self) -> np.ndarray:
        return ~np.isnan(self.crossed_at) | ~np.isnan(self.fell_at)

    def update(self, t: float, x: np.ndarray, fell: np.ndarray) -> None:
        open_ = ~self.decided & (t <= self.limit_s + 1e-9)
        fall = open_ & np.asarray(fell, bool)
        self.fell_at[fall] = t
        cross = open_ & ~fall & (np.asarray(x) >= self.finish_x)
        self.crossed_at[cross] = t

    @property
    def success(self) -> np.ndarray:
        return ~np.isnan(self.crossed_at)

    def tsr(self) -> float:
        """Share of trials that crossed in time."""
        return float(np.mean(self.success)) if len(self.success) else float("nan")


def summarise(values) -> dict:
    """Mean, standard deviation, min and max of the finite values, and how many there were."""
    x = np.asarray([v for v in values if v is not None and np.isfinite(v)], float)
    if not len(x):
        return {"n": 0, "mean": None, "std": None, "min": None, "max": None}
    return {"n": int(len(x)), "mean": float(x.mean()), "std": float(x.std()), "min": float(x.min()),
            "max": float(x.max())}
