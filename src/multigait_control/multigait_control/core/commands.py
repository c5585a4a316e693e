"""ROS-free velocity-command handling: the supported range, /cmd_vel validation and
staleness (CommandFilter), the forward-speed slew (CommandSlew) and the re-drive's stamped
commands (StampedCommands). Every component takes and returns (vx, vy, wz) in m/s, m/s, rad/s.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from multigait_msgs_py.gait_table import SPEED_MAX, SPEED_MIN


@dataclass(frozen=True)
class CommandLimits:
    """Supported velocity command range and the stale-command behaviour.

    Attributes:
        vx: forward speed range (m/s): Table 5's span.
        vy: lateral speed range (m/s); the policies were trained with v_y = 0.
        wz: yaw rate range (rad/s), as trained.
        timeout: a command older than this (s, wall clock) is stale.
        decay: deceleration (m/s^2 and rad/s^2) towards standing once stale.
        accel: largest change of the forward speed command the nodes pass on (m/s^2, on the
            tick clock; CommandSlew); 0 passes steps through. The policies were trained with one
            command per episode, so a step while moving is outside what they saw. Measured on the
            core (evaluation.command_steps): under the soak's random steps (0-2.5 m/s, held 2-10 s,
            FSM) 1.0 m/s^2 took the falls from 11 to 0 in 20 minutes (two seeds); from a walk at
            0.05-0.35 m/s stepped to 1.3-2.5 m/s (45 steps, yaw -0.3 / 0 / 0.3 rad/s) Table 5 goes
            straight to the gallop, and 7 of the 45 fell with raw steps, 0 at 1.0 m/s^2 (handing
            over through the trot at 2.4 Hz instead: 7 too). It was off by default while it made
            the stack's sim-restart test (test_faults) fail in 5 of 7 runs; with the sim holding
            its physics for late commands (multigait_sim.sim max_command_delay_ms) that test
            passed 12 of 13 with it. Set 0 for raw steps.
    """

    vx: tuple[float, float] = (SPEED_MIN, SPEED_MAX)
    vy: tuple[float, float] = (0.0, 0.0)
    wz: tuple[float, float] = (-0.5, 0.5)
    timeout: float = 1.0
    decay: float = 1.0
    accel: float = 1.0


def validate_command(limits: CommandLimits, vx: float, vy: float, wz: float,
                     topic: str = "/cmd_vel") -> tuple[np.ndarray | None, str]:
    """(vx, vy, wz) clamped to ``limits`` (3,), or None for non-finite values; the message
    is non-empty for a rejection or a clamp, naming ``topic``."""
    raw = np.array([vx, vy, wz], float)
    if not np.all(np.isfinite(raw)):
        return None, f"rejected {topic} with non-finite values {raw.tolist()}"
    lo = np.array([limits.vx[0], limits.vy[0], limits.wz[0]])
    hi = np.array([limits.vx[1], limits.vy[1], limits.wz[1]])
    clamped = np.clip(raw, lo, hi)
    msg = ""
    if not np.allclose(clamped, raw):
        msg = f"{topic} {raw.tolist()} outside the supported range; clamped to {clamped.tolist()}"
    return clamped, msg


class CommandFilter:
    """Validates /cmd_vel: rejects NaN/inf, clamps out-of-range values, decays a stale command.

    ``update`` returns (accepted, message): message is non-empty for a rejection or a
    clamp, for the node to log. ``current(now)`` is the command in force at ``now``.
    """

    def __init__(self, limits: CommandLimits = CommandLimits()):
        self.limits = limits
        self.command = np.zeros(3)
        self._received_at: float | None = None
        self._decayed = np.zeros(3)
        self._last_now: float | None = None

    @property
    def has_command(self) -> bool:
        """True once a valid command has been received."""
        return self._received_at is not None

    def update(self, vx: float, vy: float, wz: float, now: float) -> tuple[bool, str]:
        clamped, msg = validate_command(self.limits, vx, vy, wz)
        if clamped is None:
            return False, f"{msg}; keeping {self.command.tolist()}"
        self.command = clamped
        self._decayed = clamped.copy()
        self._received_at = now
        self._last_now = now
        return True, msg

    def update_twist(self, msg, now: float, log) -> None:
        """Take a geometry_msgs/Twist (linear.x, linear.y, angular.z), logging a rejection or clamp."""
        ok, why = self.update(msg.linear.x, msg.linear.y, msg.angular.z, now)
        if why:
            (log.warn if ok else log.error)(why)

    def stale(self, now: float) -> bool:
        return self._received_at is None or now - self._received_at > self.limits.timeout

    def current(self, now: float) -> np.ndarray:
        """Command in force (3,): the last valid one, or decaying to zero once stale."""
        if self._received_at is None:
            return np.zeros(3)
        if self.stale(now):
            dt = 0.0 if self._last_now is None else max(now - self._last_now, 0.0)
            step = self.limits.decay * dt
            self._decayed = np.sign(self._decayed) * np.maximum(np.abs(self._decayed) - step, 0.0)
        self._last_now = now
        return self._decayed.copy() if self.stale(now) else self.command.copy()


def slew(previous, target, accel: float, dt: float):
    """The slew law: ``target`` (m/s; a float or an array) moved from ``previous`` by at most
    ``accel`` (m/s^2) times ``dt`` (s); ``accel`` 0 passes ``target`` through."""
    if accel <= 0:
        return target
    step = accel * max(dt, 0.0)
    return previous + np.clip(np.asarray(target, float) - previous, -step, step)


class CommandSlew:
    """Limits how fast the forward speed command changes: at most ``accel`` m/s^2 of the tick
    clock (sim time in the stack, so lock-step runs stay deterministic). Starts from standing;
    ``reset`` (a restarted runner, time going back) starts from standing again. A stream that
    already respects the limit passes unchanged (a re-drive of recorded applied commands)."""

    def __init__(self, accel: float):
        if not accel >= 0:
            raise ValueError(f"command acceleration limit must be >= 0, got {accel}")
        self.accel = float(accel)
        self.reset()

    def reset(self) -> None:
        self._vx = 0.0
        self._t: float | None = None

    def apply(self, command: np.ndarray, t: float, start: float | None = None) -> np.ndarray:
        """The command (3,) to use at tick time ``t`` (s): ``command`` with v_x slewed. ``start``
        (m/s): where the first slewed value starts instead of standing, for a node that starts
        while the robot moves (a restarted selector, from the measured speed)."""
        out = np.array(command, float)
        if self._t is None and start is not None and np.isfinite(start):
            self._vx = float(start)
        if self.accel > 0:
            out[0] = float(slew(self._vx, out[0], self.accel, 0.0 if self._t is None else t - self._t))
        self._vx, self._t = float(out[0]), t
        return out


class StampedCommands:
    """Velocity commands keyed by the sim time (s) of the tick that applies them.

    A re-drive publishes the commands a recorded run applied (/cmd_vel_applied) back on
    /cmd_vel_stamped ahead of the live clock; the tick at t uses the newest one stamped
    at or before t, so the observation is bit-identical to the recorded one. Values are
    validated and clamped as by CommandFilter; entries are (stamp, (vx, vy, wz)).
    """

    def __init__(self, limits: CommandLimits = CommandLimits(), keep: int = 2000):
        self.limits = limits
        self.keep = keep
        self.entries: list[tuple[float, np.ndarray]] = []

    @property
    def active(self) -> bool:
        """True once any valid stamped command has arrived."""
        return bool(self.entries)

    def add(self, stamp: float, vx: float, vy: float, wz: float) -> tuple[bool, str]:
        """Store one command; (accepted, message) as CommandFilter.update."""
        if not np.isfinite(stamp) or stamp < 0:
            return False, f"rejected stamped command with stamp {stamp}"
        cmd, why = validate_command(self.limits, vx, vy, wz, "/cmd_vel_stamped")
        if cmd is not None:
            self.entries.append((float(stamp), cmd))
            if len(self.entries) > 1 and self.entries[-2][0] > stamp:
                self.entries.sort(key=lambda e: e[0])
            del self.entries[:-self.keep]
        return cmd is not None, why

    def at(self, t: float, eps: float = 1e-6) -> np.ndarray | None:
        """The command for the tick at t (3,), or None if none is stamped at or before t."""
        i = bisect.bisect_right(self.entries, t + eps, key=lambda e: e[0])
        return self.entries[i - 1][1].copy() if i else None

    def covers(self, t: float, eps: float = 1e-6, from_start: bool = False) -> bool:
        """True when the tick at t may run: a command stamped at or after t has arrived (a
        re-drive of a bag whose stream starts late runs its early ticks on /cmd_vel); with
        ``from_start`` (a stream expected from t = 0) also one stamped at or before t."""
        if not self.entries or self.entries[-1][0] < t - eps:
            return False
        return not from_start or self.entries[0][0] <= t + eps
