"""The gait table (paper Table 4) and the FSM schedule (Table 5).

Convention (DESIGN.md): ``duty`` is the paper's "duty cycle" gamma, the *swing*
share of the period (walk 0.25, trot 0.5, gallop 0.75), the opposite of the usual
duty factor. Phase offsets are in rad, in leg order FR, FL, RR, RL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GAIT_NAMES: tuple[str, ...] = ("walk", "trot", "gallop")

#: Layout of theta (eq. 7, GaitSpec.theta), (..., 12): per leg (FR, FL, RR, RL) the phase
#: offsets (rad), the swing shares and the periods (s).
THETA_OFFSETS, THETA_DUTIES, THETA_PERIODS = slice(0, 4), slice(4, 8), slice(8, 12)
#: Index of the gait period (s) in theta: the first leg's, which every leg shares.
THETA_PERIOD = THETA_PERIODS.start


@dataclass(frozen=True)
class GaitSpec:
    """One gait of Table 4.

    Attributes:
        name: gait name, one of GAIT_NAMES.
        phase_offset: (4,) per-leg phase offset delta_phi (rad), FR, FL, RR, RL.
        duty: swing share gamma of the period (dimensionless, 0..1), same for all legs.
        frequency: nominal gait frequency (Hz); period T = 1 / frequency.
        eval_frequencies: the two frequencies Table 6 evaluates (Hz).
    """

    name: str
    phase_offset: tuple[float, float, float, float]
    duty: float
    frequency: float
    eval_frequencies: tuple[float, float]

    def theta(self, frequency: float | None = None) -> np.ndarray:
        """Gait parameters theta (eq. 7): [offsets (4), duties (4), periods (4)]."""
        f = self.frequency if frequency is None else float(frequency)
        if not np.isfinite(f) or f <= 0.0:
            raise ValueError(f"gait frequency must be a positive finite number of Hz, got {frequency!r}")
        return np.concatenate(
            [np.asarray(self.phase_offset, float), np.full(4, self.duty), np.full(4, 1.0 / f)]
        )


PI = float(np.pi)
GAITS: dict[str, GaitSpec] = {
    "walk": GaitSpec("walk", (0.0, 0.5 * PI, 1.5 * PI, PI), 0.25, 0.8, (0.8, 1.6)),
    "trot": GaitSpec("trot", (0.0, PI, PI, 0.0), 0.5, 1.8, (1.2, 2.4)),
    "gallop": GaitSpec("gallop", (0.0, 1.6 * PI, 0.8 * PI, 0.4 * PI), 0.75, 2.8, (2.0, 3.2)),
}


def gait_index(name: str) -> int:
    """Index of a gait in the weight vector (walk, trot, gallop)."""
    try:
        return GAIT_NAMES.index(name)
    except ValueError:
        raise ValueError(f"unknown gait {name!r}; expected one of {', '.join(GAIT_NAMES)}") from None


@dataclass(frozen=True)
class FsmBand:
    """One row of Table 5: use ``gait`` at ``frequency`` (Hz) for speeds in [low, high) m/s."""

    gait: str
    frequency: float
    low: float
    high: float


#: Table 5, exactly.
FSM_TABLE: tuple[FsmBand, ...] = (
    FsmBand("walk", 0.8, 0.0, 0.38),
    FsmBand("trot", 1.2, 0.38, 0.85),
    FsmBand("gallop", 2.4, 0.85, 2.0),
    FsmBand("gallop", 3.2, 2.0, 3.0),
)
#: Supported forward-speed range (m/s): the span of Table 5.
SPEED_MIN = FSM_TABLE[0].low
SPEED_MAX = FSM_TABLE[-1].high
