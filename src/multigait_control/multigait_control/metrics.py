"""Evaluation metrics of section 4.2, shared by training, the demo, the bag analysis and evaluation.

CoT (eqs. 15, 24) is sum_j |q_dot_j tau_j| / (m g max(|v|, COT_SPEED_FLOOR)): summed
absolute joint powers (section 3.3.2), so negative work never cancels positive work,
with a floor on the speed because CoT is unbounded at standstill.
"""

from __future__ import annotations

import numpy as np

from multigait_msgs_py.robot import GRAVITY

#: Floor on |v| in the CoT denominator (m/s).
COT_SPEED_FLOOR = 0.1


def joint_power(joint_vel: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """sum_j |q_dot_j tau_j| (W) over the last axis; (..., 12) -> (...)."""
    return np.sum(np.abs(np.asarray(joint_vel) * np.asarray(torque)), axis=-1)


def cost_of_transport(power: np.ndarray, mass: np.ndarray | float, speed: np.ndarray) -> np.ndarray:
    """Dimensionless CoT from joint power (W), mass (kg) and speed (m/s), elementwise."""
    return np.asarray(power) / (np.asarray(mass) * GRAVITY * np.maximum(np.abs(speed), COT_SPEED_FLOOR))


def mean_cot(power: np.ndarray, mass: float, speed: np.ndarray) -> float:
    """CoT of a whole segment: mean power over (m g mean speed), the energy per distance form."""
    return float(np.mean(power) / (mass * GRAVITY * max(abs(float(np.mean(speed))), COT_SPEED_FLOOR)))


def tracking_rmse(v: np.ndarray, v_cmd: np.ndarray) -> float:
    """Root mean squared velocity tracking error (m/s)."""
    e = np.asarray(v, float) - np.asarray(v_cmd, float)
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def joint_velocity_ratio(t: np.ndarray, joint_vel: np.ndarray, t_switch: float, window: float = 1.0) -> float:
    """Section 4.2.4: max |q_dot| in the first ``window`` s after a switch over the max in the next.

    t (N,) s, joint_vel (N, 12) rad/s. NaN when either window holds no sample.
    """
    t = np.asarray(t)
    qd = np.abs(np.asarray(joint_vel))
    a = (t >= t_switch) & (t < t_switch + window)
    b = (t >= t_switch + window) & (t < t_switch + 2 * window)
    if not a.any() or not b.any():
        return float("nan")
    return float(qd[a].max() / max(qd[b].max(), 1e-9))
