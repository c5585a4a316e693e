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
