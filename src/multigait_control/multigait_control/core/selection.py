"""ROS-free gait selection: the /cmd_vel filter, the FSM of Table 5, fixed gaits, the learned selector.

All selectors map the current (filtered) velocity command and robot state to a
GaitCommand (one-hot weights w and theta, eq. 1).
"""

from __future__ import annotations

import bisect
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import FSM_TABLE, GAIT_NAMES, GAITS, SPEED_MAX, SPEED_MIN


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
            dt = 0.0 if self._t is None else max(t - self._t, 0.0)
            step = self.accel * dt
            out[0] = self._vx + float(np.clip(out[0] - self._vx, -step, step))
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


#: Seconds of measured forward speed that the FSM's downshift guard averages: a stride at
#: 2 Hz, over which a gait's speed oscillates.
GUARD_WINDOW_S = 0.5


def _band(speed: float) -> int:
    v = float(np.clip(abs(speed), SPEED_MIN, np.nextafter(SPEED_MAX, 0.0)))
    for i, band in enumerate(FSM_TABLE):
        if band.low <= v < band.high:
            return i
    raise AssertionError("Table 5 covers its own range")  # pragma: no cover


def _band_of(cmd: GaitCommand) -> int | None:
    """The Table 5 band of a gait command: its row, or for a gait at its faster evaluation
    frequency (trot 2.4 Hz, walk 1.6 Hz) the gait's top row; None for anything else."""
    for i, band in enumerate(FSM_TABLE):
        if band.gait == cmd.active_gait and abs(band.frequency - cmd.frequency) < 1e-6:
            return i
    rows = [i for i, band in enumerate(FSM_TABLE) if band.gait == cmd.active_gait]
    if rows and abs(GAITS[cmd.active_gait].eval_frequencies[1] - cmd.frequency) < 1e-6:
        return rows[-1]
    return None


def _same(cmd: GaitCommand, band) -> bool:
    return cmd.active_gait == band.gait and abs(cmd.frequency - band.frequency) < 1e-6


def fsm_select(speed: float) -> GaitCommand:
    """Table 5 exactly: gait and frequency for the forward speed |v_x| (m/s)."""
    band = FSM_TABLE[_band(speed)]
    return GaitCommand.for_gait(band.gait, band.frequency)


#: Longest a switch down to another gait waits for the robot to slow into that gait's row (s).
#: A gallop commanded inside the trot's row can settle above it (2.4 Hz at 0.4 / 0.7 m/s ran
#: 0.89 / 1.05 m/s), so the wait ends; the robot then runs at a settled speed, not braking.
GUARD_MAX_HOLD_S = 2.0


class GuardedFsm:
    """Table 5 with a guarded switch down, over one selector's ticks.

    ``select(t, speed, measured)``: tick time t (s), the forward command (m/s) and the robot's
    mean forward speed (m/s, SpeedWindow.mean; None: unknown, then Table 5) -> GaitCommand.

    A switch up, or between the rows of one gait, is Table 5's. A switch down to another gait
    G (the top row k of G at or above the command's row) waits while the robot's |v| is at
    or above row k's top: the current gait stays, in its row for |v|. Once |v| is below it G
    takes over at row k's frequency; if the robot is still above it after
    ``max_hold_s``, G takes over at its faster evaluation frequency (trot 2.4 Hz, walk
    1.6 Hz: feasible to 2.5 and 0.9 m/s) and goes to row k's frequency once |v| is in row k.
    Why: after a step down the gallop still ran 1.3-1.5 m/s when the command crossed 0.85 m/s,
    and the trot 1.2 Hz (feasible to 1.3 m/s) that Table 5 switches to there fell; handed to
    it at 1.0-1.1 m/s after a 2 s wait it still fell, at 2.4 Hz it did not (see
    evaluation.command_steps). ``guard=False`` is Table 5 exactly. Time going back (a
    restarted sim) starts over.
    """

    def __init__(self, guard: bool = True, max_hold_s: float = GUARD_MAX_HOLD_S):
        self.guard = guard
        self.max_hold_s = max_hold_s
        self.reset()

    def reset(self) -> None:
        self.current: GaitCommand | None = None
        #: tick time (s) since which a switch down to another gait has waited; None: not waiting
        self.waiting_since: float | None = None
        self._last_t: float | None = None

    def select(self, t: float, speed: float, measured: float | None) -> GaitCommand:
        if self._last_t is not None and t < self._last_t - 1e-9:
            self.reset()
        self._last_t = t
        cmd, waiting = self._select(t, speed, measured)
        if not waiting:
            self.waiting_since = None
        self.current = cmd
        return cmd

    def _select(self, t: float, speed: float, measured: float | None) -> tuple[GaitCommand, bool]:
        table5 = fsm_select(speed)
        now = _band_of(self.current) if self.current is not None else None
        i = _band(speed)
        if not self.guard or measured is None or now is None or i > now:
            return table5, False
        v = abs(measured)
        gait = self.current.active_gait
        if FSM_TABLE[i].gait == gait:
            # within one gait: a faster-frequency variant stays until the robot is in the row
            fast = i == now and not _same(self.current, FSM_TABLE[now])
            return (self.current if fast and v >= FSM_TABLE[i].high else table5), False
        k = max(j for j in range(i, now + 1) if FSM_TABLE[j].gait != gait)
        g = FSM_TABLE[k].gait
        if v < FSM_TABLE[k].high:
            return GaitCommand.for_gait(g, FSM_TABLE[k].frequency), False
        if self.waiting_since is None:
            self.waiting_since = t
        if t - self.waiting_since >= self.max_hold_s - 1e-9:
            return GaitCommand.for_gait(g, GAITS[g].eval_frequencies[1]), False
        hold = FSM_TABLE[min(now, max(i, _band(v)))]
        if hold.gait == gait and _same(self.current, FSM_TABLE[now]):
            return GaitCommand.for_gait(hold.gait, hold.frequency), True
        return self.current, True


class SpeedWindow:
    """The robot's measured forward speed (m/s, body x) by stamp (s, sim or wall time), for the
    FSM's downshift guard: ``mean(until)`` is the mean over the GUARD_WINDOW_S up to ``until``."""

    def __init__(self, window_s: float = GUARD_WINDOW_S):
        self.window_s = window_s
        self.samples: list[tuple[float, float]] = []

    def add(self, stamp: float, vx: float) -> None:
        if not (np.isfinite(stamp) and np.isfinite(vx)):
            return
        if self.samples and stamp < self.samples[-1][0] - 0.5:
            self.samples.clear()  # a restarted sim: time went back
        self.samples.append((float(stamp), float(vx)))
        del self.samples[:-200]

    @property
    def latest(self) -> float | None:
        """Stamp of the newest sample (s), None before the first."""
        return self.samples[-1][0] if self.samples else None

    @property
    def latest_speed(self) -> float | None:
        """The newest sample's speed (m/s), None before the first."""
        return self.samples[-1][1] if self.samples else None

    def covers(self, until: float, eps: float = 1e-6) -> bool:
        """Whether the samples reach back a whole window before ``until`` (s), so that ``mean``
        averages over strides, not over the few samples a just-started listener has."""
        return bool(self.samples) and self.samples[0][0] <= until - self.window_s + eps

    def mean(self, until: float, eps: float = 1e-6) -> float | None:
        """Mean speed (m/s) over samples stamped in (until - window_s, until]; None if there are none."""
        v = [x for t, x in self.samples if until - self.window_s + eps < t <= until + eps]
        return float(np.mean(v)) if v else None


def fixed_select(gait: str, frequency: float | None) -> GaitCommand:
    """A Table 4 gait at ``frequency`` Hz (non-positive: its nominal frequency)."""
    if gait not in GAITS:
        raise ValueError(f"unknown gait {gait!r}; expected one of {', '.join(GAIT_NAMES)}")
    return GaitCommand.for_gait(gait, frequency if frequency and frequency > 0 else None)


class LearnedSelector:
    """The RL gait selector psi (eq. 1) from a TorchScript file with metadata.

    Input (metadata "observation"): [height map (91), command (3), proprio history (h x 30),
    previous theta periods (3 gaits)]; output: logits over the gaits (3) and one
    period per gait (3, s). Offsets and duty follow Table 4 (paper's ablation).
    """

    def __init__(self, path: Path | str):
        import torch

        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(
                f"learned selector mode needs {path}, which does not exist yet "
                "(train it, or use mode:=fsm or mode:=fixed)"
            )
        extra = {"metadata.json": ""}
        try:
            self.module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
            self.metadata = json.loads(extra["metadata.json"] or "{}")
        except Exception as exc:  # noqa: BLE001
            raise ValueError(f"{path} is not a TorchScript selector: {exc}") from None
        if self.metadata.get("format") != "multigait-selector/1":
            fmt = self.metadata.get("format")
            raise ValueError(f"{path}: metadata format {fmt!r}, expected 'multigait-selector/1'")
        self.obs_dim = int(self.metadata["obs_dim"])
        self.torch = torch

    def select(self, obs: np.ndarray) -> GaitCommand:
        obs = np.asarray(obs, np.float32)
        if obs.shape != (self.obs_dim,):
            raise ValueError(f"selector observation must have {self.obs_dim} entries, got {obs.shape}")
        with self.torch.inference_mode():
            out = self.module(self.torch.as_tensor(obs)[None])[0].numpy()
        gait = GAIT_NAMES[int(np.argmax(out[:3]))]
        period = float(out[3 + GAIT_NAMES.index(gait)])
        return GaitCommand.for_gait(gait, 1.0 / period)
