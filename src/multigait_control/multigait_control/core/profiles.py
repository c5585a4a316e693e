"""Command profiles: piecewise-linear forward speed (and yaw rate) over sim time, from YAML.

YAML: ``rate`` (Hz) and ``segments``, each ``hold: {speed, duration}`` or
``ramp: {from, to, duration}`` (m/s, s); optional ``yaw_rate`` (rad/s) per segment.
Named profiles live in the package's config/profiles/.
"""


from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from multigait_control.core.paths import profile_dir


@dataclass(frozen=True)
class Segment:
    start: float  # s
    duration: float  # s
    v0: float  # m/s
    v1: float  # m/s
    yaw_rate: float = 0.0  # rad/s


class VelocityProfile:
    """Piecewise-linear forward speed v(t) (m/s) over sim time t (s)."""

    def __init__(self, segments: list[Segment], rate: float = 20.0):
        if not segments:
            raise ValueError("a profile needs at least one segment")
        self.segments = segments
        self.rate = float(rate)
        self.duration = segments[-1].start + segments[-1].duration

    @classmethod
    def from_dict(cls, spec: dict) -> VelocityProfile:
        t, segs = 0.0, []
        for i, item in enumerate(spec.get("segments") or []):
            if not isinstance(item, dict) or len(item) != 1:
                raise ValueError(f"segment {i}: expected one of hold/ramp, got {item!r}")
            (kind, body), = item.items()
            try:
                d = float(body["duration"])
                if kind == "hold":
                    v0 = v1 = float(body["speed"])
                elif kind == "ramp":
                    v0, v1 = float(body["from"]), float(body["to"])
                else:
                    raise ValueError(f"segment {i}: unknown kind {kind!r} (hold or ramp)")
            except (KeyError, TypeError) as exc:
                raise ValueError(f"segment {i} ({kind}): missing or bad field {exc}") from None
            if not (d > 0 and np.isfinite([v0, v1]).all()):
                raise ValueError(f"segment {i}: duration must be > 0 and speeds finite")
            segs.append(Segment(t, d, v0, v1, float(body.get("yaw_rate", 0.0))))
            t += d
        return cls(segs, float(spec.get("rate", 20.0)))

    @classmethod
    def load(cls, name_or_path: str) -> VelocityProfile:
        p = Path(name_or_path)
        if not p.exists():
            p = profile_dir() / f"{name_or_path}.yaml"
        if not p.exists():
            known = ", ".join(sorted(q.stem for q in profile_dir().glob("*.yaml")))
            raise FileNotFoundError(f"no profile {name_or_path!r} (a YAML path, or one of: {known})")
        with open(p) as f:
            return cls.from_dict(yaml.safe_load(f) or {})

    def command(self, t: float) -> tuple[float, float]:
        """(v_x m/s, yaw rate rad/s) at sim time t; the last value after the end."""
        for s in self.segments:
            if t < s.start + s.duration:
                a = np.clip((t - s.start) / s.duration, 0.0, 1.0)
                return float(s.v0 + a * (s.v1 - s.v0)), s.yaw_rate
        last = self.segments[-1]
        return last.v1, last.yaw_rate


#: After its last segment a profile's stamped stream holds the last command for this long
#: (s) and then decays to standing at DECAY m/s^2, as a stale /cmd_vel does (CommandLimits).
HOLD_AFTER_END = 1.0
DECAY = 1.0
#: Stamp of the last message of a stamped stream: standing from then on, for every later tick.
END_OF_STREAM = 1e9


class StampedSchedule:
    """A profile as the stamped command stream of the control ticks, for /cmd_vel_stamped.

    The command applied at tick t (s of sim time, a multiple of ``dt``) is
    ``profile.command(t - start)`` (zero before ``start``); after the profile it holds for
    HOLD_AFTER_END s, decays to zero at DECAY m/s^2, and a last zero command stamped
    END_OF_STREAM covers every later tick. ``due(now, lead)`` gives the entries not yet
    sent with stamps up to ``now + lead``, so a lock-step consumer never waits.
    """

    def __init__(self, profile: VelocityProfile, start: float = 0.0, dt: float = 0.02):
        self.profile, self.start, self.dt = profile, float(start), float(dt)
        self.next_k = 0
        self.done = False
        end_v, end_w = profile.command(profile.duration)
        self.end = self.start + profile.duration
        self.decay_end = self.end + HOLD_AFTER_END + max(abs(end_v), abs(end_w)) / DECAY

    def command(self, t: float) -> tuple[float, float]:
        """(v_x m/s, yaw rate rad/s) for the tick at sim time t."""
        if t < self.start - 1e-9:
            return 0.0, 0.0
        if t <= self.end + HOLD_AFTER_END + 1e-9:
            return self.profile.command(t - self.start)
        v, w = self.profile.command(self.profile.duration)
        dv = DECAY * (t - self.end - HOLD_AFTER_END)
        shrink = lambda x: float(np.sign(x) * max(abs(x) - dv, 0.0))  # noqa: E731
        return shrink(v), shrink(w)

    def due(self, now: float, lead: float) -> list[tuple[float, float, float]]:
        """(stamp, v_x, yaw rate) of the ticks up to now + lead not returned before; after
        the decay, the END_OF_STREAM entry once, then nothing."""
        out = []
        while not self.done:
            t = self.next_k * self.dt
            if t > now + lead + 1e-9:
                break
            if t > self.decay_end + 1e-9:
                # standing from this tick on (the sentinel only says the stream goes no further)
                out += [(t, 0.0, 0.0), (END_OF_STREAM, 0.0, 0.0)]
                self.done = True
                break
            out.append((t, *self.command(t)))
            self.next_k += 1
        return out
