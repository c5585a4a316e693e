"""Episode terminations of the training environment, as pure functions on (N,) arrays."""

from __future__ import annotations

import numpy as np

from multigait_control.core import falls
from multigait_control.core.falls import FALL_GRAVITY_Z, TRAINING_FALL_HEIGHT

__all__ = ["FALL_GRAVITY_Z", "FALL_HEIGHT", "diverged", "fell", "off_grid", "time_out"]

#: Trunk height above the ground (m) under which an episode ends as a fall (core.falls).
FALL_HEIGHT = TRAINING_FALL_HEIGHT
#: |q_dot| (rad/s or m/s) beyond which the physics counts as diverged.
DIVERGED_SPEED = 1e3


def diverged(state: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """(N,) a non-finite physics state (N, nstate) or an exploding velocity (N, nv)."""
    return ~np.all(np.isfinite(state), axis=1) | (np.abs(qvel).max(axis=1) > DIVERGED_SPEED)


def fell(gravity_z: np.ndarray, height: np.ndarray, diverged_: np.ndarray,
         body_contact: np.ndarray | None = None) -> np.ndarray:
    """(N,) the robot is down: tilted past 60 deg, trunk under FALL_HEIGHT m, diverged, or
    (where ``body_contact`` is given) a body zone on the ground; core.falls.fell at once."""
    return falls.fell(gravity_z, height, diverged_, body_contact)


def off_grid(xy: np.ndarray, origin: tuple[float, float], size: tuple[float, float], margin: float = 1.0
             ) -> np.ndarray:
    """(N,) the trunk (x, y) (N, 2) is within ``margin`` m of the height field's edge."""
    x, y = xy[:, 0], xy[:, 1]
    return (x < origin[0] + margin) | (x > origin[0] + size[0] - margin) | \
        (y < origin[1] + margin) | (y > origin[1] + size[1] - margin)


def time_out(episode_length: np.ndarray, max_length: int, off_grid_: np.ndarray, fell_: np.ndarray) -> np.ndarray:
    """(N,) the episode ends without a failure: its length is reached, or it left the grid
    standing (a bootstrapped end, not a fall)."""
    return (episode_length >= max_length) | (off_grid_ & ~fell_)
