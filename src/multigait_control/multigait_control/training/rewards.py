"""Single-gait reward terms (paper eqs. 10 to 19), as small pure functions.

Each term maps the state to a non-negative error x; the reward is the Gaussian kernel
F(x) = alpha exp(-beta x^2) (eq. 18) with alpha and beta from RewardConfig under the
term's name, so every term is a positive reward in (0, alpha].

Shapes: N environments, S physics substeps per control step, 4 feet, 12 joints.
Per-substep quantities are averaged over the control step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from multigait_control.core import metrics


def kernel(x: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """Eq. 18: alpha exp(-beta x^2)."""
    return alpha * np.exp(-beta * np.square(x))


def velocity_error(command: np.ndarray, lin_vel_b: np.ndarray, yaw_rate: np.ndarray,
                   yaw_weight: float = 0.5) -> np.ndarray:
    """Eq. 10, (N,): ||v* - v|| over (v_x, v_y) in the body frame (m/s).

    The yaw rate (rad/s) enters with weight ``yaw_weight`` so that /cmd_vel's angular.z
    is tracked too (the paper commands linear velocity only).
    """
    ex = command[:, 0] - lin_vel_b[:, 0]
    ey = command[:, 1] - lin_vel_b[:, 1]
    ew = yaw_weight * (command[:, 2] - yaw_rate)
    return np.sqrt(ex * ex + ey * ey + ew * ew)


def low_pass(prev: np.ndarray, x: np.ndarray, dt: float, tau: np.ndarray) -> np.ndarray:
    """One step of a first-order low-pass (backward Euler): prev + dt / (tau + dt) (x - prev).

    prev, x (N, K); dt (s); tau (N,) time constants (s), 0 passes x through.
    """
    gain = dt / (np.asarray(tau, float) + dt)
    return prev + gain[:, None] * (x - prev)


def orientation_error(gravity_b: np.ndarray) -> np.ndarray:
    """Eq. 11, (N,): ||k* - k|| with k* = (0, 0, -1), the upright gravity direction."""
    return np.linalg.norm(gravity_b - np.array([0.0, 0.0, -1.0]), axis=-1)


def height_error(height: np.ndarray, target: float) -> np.ndarray:
    """Eq. 12, (N,): |p_z* - p_z| (m), trunk height above the ground below it."""
    return np.abs(target - height)


def swing_force(foot_force: np.ndarray, swing: np.ndarray) -> np.ndarray:
    """Eq. 13, (N,): sum_i C_i ||F_i|| (N), foot force (N, S, 4) while the foot should swing."""
    return np.mean(np.sum(swing[:, None, :] * foot_force, axis=-1), axis=1)


def stance_velocity(foot_vel: np.ndarray, swing: np.ndarray) -> np.ndarray:
    """Eq. 14, (N,): sum_i (1 - C_i) ||v_f,i|| (m/s), foot_vel (N, S, 4, 3) world frame."""
    speed = np.linalg.norm(foot_vel, axis=-1)
    return np.mean(np.sum((1.0 - swing[:, None, :]) * speed, axis=-1), axis=1)


def cost_of_transport(joint_vel: np.ndarray, torque: np.ndarray, mass: np.ndarray,
                      speed: np.ndarray) -> np.ndarray:
    """Eqs. 15 and 24, (N,): sum_j |q_dot_j tau_j| / (m g max(|v|, metrics.COT_SPEED_FLOOR)).

    Summed absolute joint powers (section 3.3.2), so negative work cannot cancel
    positive work; joint_vel, torque (N, S, 12); mass (N,) kg; speed (N,) m/s.
    """
    return metrics.cost_of_transport(np.mean(metrics.joint_power(joint_vel, torque), axis=1), mass, speed)


def torque_rate(torque: np.ndarray, torque_prev: np.ndarray) -> np.ndarray:
    """Eq. 16, (N,): ||tau - tau_prev|| (N m) between consecutive control steps."""
    return np.linalg.norm(torque - torque_prev, axis=-1)


def joint_speed(joint_vel: np.ndarray) -> np.ndarray:
    """Eq. 17, (N,): ||q_dot|| (rad/s)."""
    return np.linalg.norm(joint_vel, axis=-1)


TERMS: tuple[str, ...] = (
    "velocity", "orientation", "height", "swing", "stance", "energy", "smooth", "jointvel",
)


@dataclass(frozen=True)
class RewardConfig:
    """Kernel parameters per term (eq. 18): alpha (weight) and beta (1/unit^2 of the error).

    Attributes:
        alpha: weight per term name in TERMS.
        beta: scaling per term name (velocity 1/(m/s)^2, orientation 1, height 1/m^2,
            swing 1/N^2, stance 1/(m/s)^2, energy 1, smooth 1/(N m)^2, jointvel 1/(rad/s)^2).
        height_target: p_z*, trunk height above the ground (m).
        yaw_weight: weight of the yaw-rate error inside the velocity term.
        velocity_filter_periods: the velocity term's error (eq. 10) is taken on the body
            velocity (v_x, v_y, yaw rate) low-passed with a time constant of this many gait
            periods (low_pass, from rest at each reset), so it measures the speed a stride
            makes good; 0 (the paper's form, and the first recipes' policies): the
            instantaneous velocity. Why: at 0.3 m/s the committed walk's forward speed swings
            0.12-0.16 m/s (std) within a 0.8 Hz stride, more than its mean shortfall, so the
            instantaneous error did not fall as the mean speed reached the command, while the
            stance and orientation terms paid more for the longer step: the reward's optimum
            was the shortfall (experiments/overcommand.py).
        energy_tracking_gate: pay the energy term (eq. 15) only as far as the command is
            tracked, multiplied by exp(-beta_velocity e_v^2). Off (the paper's form) by default.
            Why: a standing robot has next to no joint power, so eq. 15's CoT is near zero and
            its kernel pays its maximum there; at twice the energy weight the trot learned to
            stand at fast commands (docs/experiments, "Is it the energy weight?").
    """

    alpha: dict = field(default_factory=lambda: {
        "velocity": 2.0, "orientation": 0.5, "height": 0.3, "swing": 0.5,
        "stance": 0.5, "energy": 0.3, "smooth": 0.15, "jointvel": 0.15,
    })
    beta: dict = field(default_factory=lambda: {
        "velocity": 2.0, "orientation": 10.0, "height": 100.0, "swing": 1.0 / 40.0**2,
        "stance": 2.0, "energy": 1.0, "smooth": 1.0 / 30.0**2, "jointvel": 1.0 / 30.0**2,
    })
    height_target: float = 0.28
    yaw_weight: float = 0.5
    velocity_filter_periods: float = 0.0
    energy_tracking_gate: bool = False

    def __post_init__(self):
        if self.velocity_filter_periods < 0:
            raise ValueError(f"velocity_filter_periods must be >= 0, not {self.velocity_filter_periods}")


def reward_terms(errors: dict[str, np.ndarray], config: RewardConfig) -> dict[str, np.ndarray]:
    """Kernelised reward per term, (N,) each, from the raw errors keyed by term name."""
    terms = {k: kernel(errors[k], config.alpha[k], config.beta[k]) for k in TERMS}
    if config.energy_tracking_gate:
        terms["energy"] = terms["energy"] * kernel(errors["velocity"], 1.0, config.beta["velocity"])
    return terms
