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

PROFILE_DIR = Path(__file__).resolve().parents[2] / "config" / "profiles"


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
            p = PROFILE_DIR / f"{name_or_path}.yaml"
        if not p.exists():
            known = ", ".join(sorted(q.stem for q in PROFILE_DIR.glob("*.yaml")))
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
