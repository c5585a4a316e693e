"""The joint PD law and action latency, shared by the sim node and the training environment.

The PD law is tau = clip(s * (kp (q* - q) - kd q_dot), -tau_max, tau_max), with s the
motor strength (1 nominally; Table 2 randomises it in [0.8, 1.2]) and kp, kd scaled by
the PD factor (Table 2: [0.9, 1.1]). It is realised as MuJoCo position servos whose
gains this module writes, so MuJoCo evaluates it at every physics step (1 kHz in the
sim node) with the implicit treatment of kd, which keeps it stable at any timestep the
training uses.

A policy's action a becomes the target q* = q_default + action_scale x clip(a, +-action_clip)
(``action_to_target``, the one place training and the runner do it). The target may lie up to
``PDConfig.target_margin`` rad beyond the joint range (``clip_target``). At 0 (every policy
trained before the margin existed) a stance knee at its nominal -1.5 rad can ask at most
kp x 0.584 rad = 11.7 N m of extension torque, since its stop is at -0.916 rad; legged_gym, the
paper's simulator family, computes the torque from any target and clips only the action (at
100) and the torque. ``TARGET_MARGIN_FREE`` leaves the target to the action clip, which at 10
(+-2.5 rad about the default pose) bounds it first: the knee may then ask for up to +1.0 rad,
1.9 rad past its stop, kp x 1.9 = 38 N m at rest, past tau_max.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from multigait_msgs_py.robot import DEFAULT_JOINT_POS, JOINT_LOWER, JOINT_UPPER, TORQUE_LIMIT

#: A target margin (rad) wide enough to leave the PD's targets effectively unclipped (module docstring).
TARGET_MARGIN_FREE = 2.5


@dataclass(frozen=True)
class PDConfig:
    """Joint PD gains.

    Attributes:
        kp: stiffness (N m/rad), same for every joint.
        kd: damping (N m s/rad), same for every joint.
        action_scale: joint target offset per unit of policy action (rad).
        target_margin: how far (rad) beyond the joint range a target may lie; 0 clips it at the
            joint limits, ``TARGET_MARGIN_FREE`` leaves it to the action clip (module
            docstring). At most ``TARGET_MARGIN_FREE``, which is what the simulator accepts.
        action_clip: bound on the raw policy action (dimensionless, +-), applied before the
            scale; every committed policy was trained with 10.
    """

    kp: float = 20.0
    kd: float = 0.5
    action_scale: float = 0.25
    target_margin: float = 0.0
    action_clip: float = 10.0

    def __post_init__(self):
        if not 0.0 <= self.target_margin <= TARGET_MARGIN_FREE:
            raise ValueError(f"target_margin {self.target_margin} rad must be in [0, {TARGET_MARGIN_FREE}]")
        if not self.action_clip > 0.0:
            raise ValueError(f"action_clip {self.action_clip} must be positive")


def clip_target(q_target: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Joint targets (..., 12) rad clipped to the joint range widened by ``margin`` rad."""
    return np.clip(q_target, JOINT_LOWER - margin, JOINT_UPPER + margin)


def action_to_target(action: np.ndarray, config: PDConfig, margin: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Policy actions (..., 12) -> (the actions clipped to +-``config.action_clip``, the joint
    targets (..., 12) rad they ask for: default pose + action_scale x clipped action, clipped to
    the joint range widened by ``margin`` rad, ``config.target_margin`` when None)."""
    a = np.clip(np.asarray(action, float), -config.action_clip, config.action_clip)
    margin = config.target_margin if margin is None else margin
    return a, clip_target(DEFAULT_JOINT_POS + config.action_scale * a, margin)


def apply_pd_gains(
    m: mujoco.MjModel,
    actuator_ids: np.ndarray,
    config: PDConfig,
    motor_strength: float = 1.0,
    pd_factor: float = 1.0,
) -> None:
    """Write the PD law into the model's position servos (see the module docstring). The servos'
    control range becomes the widest the simulator accepts (joint range +- TARGET_MARGIN_FREE):
    the targets are clipped in code (``clip_target``) by whoever sets them, to their margin."""
    kp = config.kp * pd_factor * motor_strength
    kd = config.kd * pd_factor * motor_strength
    for a, limit, lo, hi in zip(actuator_ids, TORQUE_LIMIT, JOINT_LOWER, JOINT_UPPER, strict=True):
        m.actuator_gainprm[a, 0] = kp
        m.actuator_biasprm[a, 0:3] = (0.0, -kp, -kd)
        m.actuator_forcerange[a] = (-limit, limit)
        m.actuator_forcelimited[a] = 1
        m.actuator_ctrlrange[a] = (lo - TARGET_MARGIN_FREE, hi + TARGET_MARGIN_FREE)
        m.actuator_ctrllimited[a] = 1


def pd_torque(
    target: np.ndarray, q: np.ndarray, qd: np.ndarray, config: PDConfig, motor_strength: float = 1.0,
    pd_factor: float = 1.0,
) -> np.ndarray:
    """The PD law in closed form (N m), for checks and for analysis of logged data."""
    s = motor_strength * pd_factor
    tau = s * (config.kp * (target - q) - config.kd * qd)
    return np.clip(tau, -TORQUE_LIMIT, TORQUE_LIMIT)


def substeps(physics_dt: float, control_dt: float) -> int:
    """Physics (and PD) steps per policy step; ValueError unless ``physics_dt`` (s) divides
    ``control_dt`` (s). Why refuse: a rounded count would run the policy at n * physics_dt, not
    at control_dt. The Simulator and the training environment both take their count from here.
    """
    n = int(round(control_dt / physics_dt)) if physics_dt > 0 else 0
    if n < 1 or abs(n * physics_dt - control_dt) > 1e-9:
        raise ValueError(f"physics_dt {physics_dt} s must divide control_dt {control_dt} s")
    return n


def delayed_targets(
    previous: np.ndarray, new: np.ndarray, delay_steps: np.ndarray | int, n_substeps: int
) -> np.ndarray:
    """Per-physics-step joint targets for one control period with action latency.

    The new target takes effect ``delay_steps`` physics steps after the policy tick;
    until then the previous one is held.

    Args:
        previous: (N, 12) targets in force before the tick (rad).
        new: (N, 12) targets of this tick (rad).
        delay_steps: (N,) or scalar latency in physics steps (clipped to n_substeps).
        n_substeps: physics steps per control period.
    Returns:
        (N, n_substeps, 12) targets.
    """
    previous = np.atleast_2d(previous)
    new = np.atleast_2d(new)
    delay = np.broadcast_to(np.asarray(delay_steps), (previous.shape[0],))
    k = np.arange(n_substeps)[None, :, None]
    hold = k < delay[:, None, None]
    return np.where(hold, previous[:, None, :], new[:, None, :])
