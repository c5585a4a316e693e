"""Passive joint dynamics of the A1 model: the one set read by the sim, training and evaluation.

The default is the paper's simulator (Isaac Gym with the legged_gym-family A1
description, whose URDF joints carry ``<dynamics damping="0" friction="0"/>``): the PD
law (kp 20, kd 0.5) is the only joint damping and there is no joint friction. A small
rotor armature stays: at the 5 ms training step it keeps the light calf joints stable
(a randomised gallop env under random actions reached 53 rad/s without it and 34 with it;
docs/DECISIONS.md, "Joint dynamics"). A user who models a real drivetrain sets
non-zero damping and friction loss here (sim node parameters ``joint_damping``,
``joint_frictionloss``, ``joint_armature``; training ``env.joint.*``), and training may
randomise the damping (``EnvConfig.joint_damping_range``).

``models/a1.xml`` carries the same defaults, but the values in force are always the
ones ``apply_joint_dynamics`` writes, so the XML is never a second source.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class JointDynamics:
    """Passive dynamics of every leg joint (the same on all 12).

    Attributes:
        damping: viscous joint damping (N m s/rad), on top of the PD's kd; the paper's
            simulator has 0. MuJoCo Menagerie's A1 uses 1 to 2 for kp 100 servos.
        frictionloss: dry (Coulomb) joint friction (N m); the paper's simulator has 0.
        armature: rotor inertia reflected at the joint (kg m^2).
    """

    damping: float = 0.0
    frictionloss: float = 0.0
    armature: float = 0.01

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"joint {name} must be a finite number >= 0, got {value!r}")

    def to_metadata(self) -> dict:
        return {k: float(v) for k, v in asdict(self).items()}


def apply_joint_dynamics(m: mujoco.MjModel, dof_adr: np.ndarray, dyn: JointDynamics,
                         damping: float | None = None) -> None:
    """Write ``dyn`` into the model's leg DOFs; ``damping`` overrides dyn.damping (randomisation)."""
    m.dof_damping[dof_adr] = dyn.damping if damping is None else damping
    m.dof_frictionloss[dof_adr] = dyn.frictionloss
    m.dof_armature[dof_adr] = dyn.armature
