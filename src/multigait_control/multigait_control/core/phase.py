"""Gait phase generator (paper eqs. 6 to 9, convention of DESIGN.md).

Convention, stated once and used everywhere (training, nodes, evaluation):

* Each leg i has gait parameters theta_i = (delta_phi_i, gamma_i, T_i): phase offset
  (rad), the paper's "duty cycle" gamma_i = the *swing* share of the period, and the
  period T_i (s).
* The leg's normalised clock u_i in [0, 1) is *integrated* at 1 / T_i per second,
  so a change of T never makes the phase jump. The offset is applied to the clock
  (``u_i = frac(clock_i + delta_phi_i / 2 pi)``), never after the piecewise map,
  which would distort the swing length (eq. 9's printed form).
* phi_i runs 0 to pi during the swing (the first gamma_i of the period) and pi to
  2 pi during the stance. C_i = 1 (swing) while phi_i < pi; eq. 19's "phi_i > 0"
  is read as sin(phi_i) > 0.
* The signal is g = [sin phi_0, cos phi_0, ..., sin phi_3, cos phi_3] (8,).
* When the offsets or the duty change (a gait switch), they move towards the new
  values at a bounded rate (``offset_rate`` rad/s, ``duty_rate`` 1/s) along the
  shortest way round, so the phase signal moves by a bounded step per tick instead
  of jumping.

All arrays are batched over environments: shape (N, 4) per leg quantity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from multigait_msgs_py.gait_table import THETA_DUTIES, THETA_OFFSETS, THETA_PERIODS

TWO_PI = 2.0 * np.pi


def split_theta(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split theta (..., 12) into offsets (..., 4) rad, duties (..., 4), periods (..., 4) s."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape[-1] != 12:
        raise ValueError(f"theta must have 12 entries (4 offsets, 4 duties, 4 periods), got shape {theta.shape}")
    return theta[..., THETA_OFFSETS], theta[..., THETA_DUTIES], theta[..., THETA_PERIODS]


def phase_from_clock(u: np.ndarray, duty: np.ndarray) -> np.ndarray:
    """Piecewise map of eq. 9: normalised time u in [0, 1) to phi in [0, 2 pi).

    phi = pi u / gamma during the swing (u < gamma), then
    phi = pi + pi (u - gamma) / (1 - gamma) during the stance.
    """
    u = np.mod(u, 1.0)
    duty = np.clip(duty, 1e-3, 1.0 - 1e-3)
    swing = u < duty
    return np.where(swing, np.pi * u / duty, np.pi + np.pi * (u - duty) / (1.0 - duty))


def phase_signal(phi: np.ndarray) -> np.ndarray:
    """(..., 4) phases to the (..., 8) signal [sin phi_0, cos phi_0, ..., sin phi_3, cos phi_3]."""
    out = np.empty(phi.shape[:-1] + (8,), dtype=float)
    out[..., 0::2] = np.sin(phi)
    out[..., 1::2] = np.cos(phi)
    return out


def swing_indicator(phi: np.ndarray) -> np.ndarray:
    """C_i (eq. 19): 1.0 while leg i should swing (phi_i < pi), else 0.0."""
    return (np.mod(phi, TWO_PI) < np.pi).astype(float)


@dataclass(frozen=True)
class PhaseConfig:
    """Phase generator settings.

    Attributes:
        offset_rate: maximum rate (rad/s) at which a leg's phase offset moves to a
            newly commanded one; inf applies a new offset at once.
        duty_rate: maximum rate (1/s) at which a leg's duty moves to a new one.
    """

    offset_rate: float = 2.0 * np.pi
    duty_rate: float = 2.0


class PhaseGenerator:
    """Batched, integrating gait phase generator (see the module docstring)."""

    def __init__(self, num_envs: int, theta: np.ndarray, config: PhaseConfig = PhaseConfig()):
        self.config = config
        self.num_envs = int(num_envs)
        off, duty, period = split_theta(np.broadcast_to(theta, (self.num_envs, 12)))
        self.clock = np.zeros((self.num_envs, 4))
        self.offset = off.copy()
        self.duty = duty.copy()
        self.period = period.copy()
        self.reset(np.arange(self.num_envs), theta)

    def reset(self, env_ids: np.ndarray, theta: np.ndarray, clock: np.ndarray | None = None) -> None:
        """Set the parameters of ``env_ids`` at once (no slewing) and restart their clocks."""
        off, duty, period = split_theta(np.broadcast_to(theta, (len(env_ids), 12)))
        self._validate(duty, period)
        self.offset[env_ids] = off
        self.duty[env_ids] = duty
        self.period[env_ids] = period
        self.clock[env_ids] = 0.0 if clock is None else clock

    @staticmethod
    def _validate(duty: np.ndarray, period: np.ndarray) -> None:
        if not (np.all(np.isfinite(duty)) and np.all(np.isfinite(period))):
            raise ValueError("gait duty and period must be finite")
        if np.any(period <= 0.0):
            raise ValueError(f"gait periods must be positive, got {period}")
        if np.any((duty <= 0.0) | (duty >= 1.0)):
            raise ValueError(f"gait duty cycles must lie strictly between 0 and 1, got {duty}")

    def step(self, dt: float, theta: np.ndarray | None = None) -> np.ndarray:
        """Advance every clock by dt (s) towards the commanded theta (N, 12) or (12,).

        Returns phi (N, 4) in [0, 2 pi) after the step.
        """
        if theta is not None:
            off, duty, period = split_theta(np.broadcast_to(theta, (self.num_envs, 12)))
            self._validate(duty, period)
            self.period = period.copy()
            d_off = np.mod(off - self.offset + np.pi, TWO_PI) - np.pi
            max_off = self.config.offset_rate * dt
            self.offset = np.mod(self.offset + np.clip(d_off, -max_off, max_off), TWO_PI)
            max_duty = self.config.duty_rate * dt
            self.duty = self.duty + np.clip(duty - self.duty, -max_duty, max_duty)
        self.clock = np.mod(self.clock + dt / self.period, 1.0)
        return self.phase()

    def phase(self) -> np.ndarray:
        """Current phi (N, 4) in [0, 2 pi)."""
        return phase_from_clock(self.clock + self.offset / TWO_PI, self.duty)

    def signal(self) -> np.ndarray:
        """Current phase signal g (N, 8)."""
        return phase_signal(self.phase())

    def swing(self) -> np.ndarray:
        """Current swing indicator C (N, 4)."""
        return swing_indicator(self.phase())
