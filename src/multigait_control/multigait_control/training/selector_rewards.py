"""The gait selector's reward terms (paper eqs. 20 to 24), as small pure functions.

One selector step (0.2 s, K = 10 control steps) is scored from what its K steps measured;
N environments. Each function returns the term's value (N,) before its weight; the reward
is sum_k weight_k * term_k with the weights of SelectorRewardConfig under the same names
(tracking's is the kernel's alpha; the others are penalties, entered with a minus sign).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from multigait_control.core import metrics

TERMS: tuple[str, ...] = ("tracking", "survival", "decision", "safety", "cot")


def tracking(speed_error: np.ndarray, beta: float) -> np.ndarray:
    """Eq. 20 without alpha, (N,): exp(-beta x^2) of x, the RMS over the step of ||v* - v|| (m/s)."""
    return np.exp(-beta * np.square(speed_error))


def survival(falls: np.ndarray) -> np.ndarray:
    """Eq. 21 without alpha, (N,): -K_fail, the number of falls during the step."""
    return -np.asarray(falls, float)


def decision_change(weights: np.ndarray, frequency: np.ndarray, prev_weights: np.ndarray,
                    prev_frequency: np.ndarray) -> np.ndarray:
    """Eq. 22 without alpha, (N,): -||theta - theta_prev|| over the decision the selector makes,
    [one-hot w (3), frequency (Hz)]: sqrt(2) for a change of gait, |delta f| (Hz) within one."""
    dw = np.asarray(weights, float) - prev_weights
    df = np.asarray(frequency, float) - prev_frequency
    return -np.sqrt(np.sum(dw * dw, axis=1) + df * df)


def safety(max_joint_speed: np.ndarray) -> np.ndarray:
    """Eq. 23 without alpha, (N,): -max |q_dot| (rad/s) over the joints and the step's substeps."""
    return -np.asarray(max_joint_speed, float)


def cot(power: np.ndarray, mass: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Eq. 24 without alpha, (N,): -CoT of the step, its mean summed |q_dot tau| (W) over
    m g (kg, m/s^2) times its mean speed (m/s, floored at core.metrics.COT_SPEED_FLOOR)."""
    return -metrics.cost_of_transport(power, mass, speed)


@dataclass(frozen=True)
class SelectorRewardConfig:
    """Weights alpha_9..alpha_13 under the term names, and the tracking kernel's beta.

    Attributes:
        weights: per term of TERMS, its weight (tracking: the kernel's alpha).
        tracking_beta: beta_9 (s^2/m^2): at 5 a 0.2 m/s RMS error keeps 82 % of the kernel.
    """

    weights: dict[str, float] = field(default_factory=lambda: {
        "tracking": 1.0, "survival": 10.0, "decision": 0.05, "safety": 0.005, "cot": 0.3})
    tracking_beta: float = 5.0

    def __post_init__(self):
        if set(self.weights) != set(TERMS):
            raise ValueError(f"selector reward weights must name exactly {TERMS}, got {sorted(self.weights)}")


def reward_terms(m: dict[str, np.ndarray], config: SelectorRewardConfig) -> dict[str, np.ndarray]:
    """Each weighted term (N,) from one step's measurements ``m``: speed_error, falls, weights,
    frequency, prev_weights, prev_frequency, max_joint_speed, power, mass, speed."""
    w = config.weights
    raw = {
        "tracking": tracking(m["speed_error"], config.tracking_beta),
        "survival": survival(m["falls"]),
        "decision": decision_change(m["weights"], m["frequency"], m["prev_weights"], m["prev_frequency"]),
        "safety": safety(m["max_joint_speed"]),
        "cot": cot(m["power"], m["mass"], m["speed"]),
    }
    return {k: w[k] * v for k, v in raw.items()}
