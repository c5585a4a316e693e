"""The policy observation: one builder shared by the training environment and the policy node.

Proprioceptive state (section 3.1), per environment, 30 numbers:
    s = [k (3): gravity direction in the body frame (unit vector),
         omega (3): body angular velocity (rad/s) * ang_vel_scale,
         q - q_default (12): joint positions relative to the nominal pose (rad),
         q_dot (12): joint velocities (rad/s) * joint_vel_scale]

Actor observation (OBS_LAYOUT order), per environment:
    [s_t (30), command (3), phase (8), last_action (12), history (25 x 30)]
or, with ``ObservationConfig.frequency_input``,
    [s_t (30), command (3), phase (8), last_action (12), frequency (1), history (25 x 30)]
or, with ``ObservationConfig.phase_input`` off (the EG baseline, whose gaits emerge),
    [s_t (30), command (3), last_action (12), history (25 x 30)]
where command = [v_x * lin_vel_scale, v_y * lin_vel_scale, omega_z * yaw_rate_scale]
(m/s, m/s, rad/s in the body frame), phase is the signal of multigait_control.core.phase,
last_action the previous raw policy output a_{t-1}, frequency the gait frequency 1 / T_0 (Hz,
leg 0's period of theta) and history the states s_{t-1}, ..., s_{t-h} (newest first) that the
estimator encodes (eq. 2).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from multigait_msgs_py.robot import DEFAULT_JOINT_POS, NUM_JOINTS

PROPRIO_DIM = 30
COMMAND_DIM = 3
PHASE_DIM = 8
ACTION_DIM = NUM_JOINTS
FREQUENCY_DIM = 1
#: Where the scaled command sits in the actor observation (ObservationConfig.layout: after s_t).
COMMAND_SLICE = slice(PROPRIO_DIM, PROPRIO_DIM + COMMAND_DIM)


@dataclass(frozen=True)
class ObservationConfig:
    """Observation scales and noise.

    Attributes:
        history_length: h, number of past proprioceptive states the estimator sees.
        ang_vel_scale: multiplier on body angular velocity (rad/s -> obs units).
        joint_vel_scale: multiplier on joint velocities (rad/s -> obs units).
        lin_vel_scale: multiplier on the commanded linear velocity (m/s).
        yaw_rate_scale: multiplier on the commanded yaw rate (rad/s).
        noise_gravity: std of uniform-equivalent noise on the gravity vector (unitless).
        noise_ang_vel: noise std on angular velocity (rad/s, before scaling).
        noise_joint_pos: noise std on joint positions (rad).
        noise_joint_vel: noise std on joint velocities (rad/s, before scaling).
        frequency_input: give the actor the gait frequency (Hz) after last_action (and the
            critic at its end, training.critic_layout). Off by default, as in the paper (the
            phase signal alone); why it exists and what it did: README, "Does the walk know
            its gait frequency?".
        phase_input: give the actor the gait phase signal (eq. 7). On for the gait-conditioned
            policies; off for the emergent-gait (EG) baseline of section 4.1 (Fu et al. 2021),
            which has no gait command, so no phase segment at all (the critic keeps it).
    """

    history_length: int = 25
    ang_vel_scale: float = 0.25
    joint_vel_scale: float = 0.05
    lin_vel_scale: float = 2.0
    yaw_rate_scale: float = 0.25
    noise_gravity: float = 0.05
    noise_ang_vel: float = 0.2
    noise_joint_pos: float = 0.01
    noise_joint_vel: float = 1.5
    frequency_input: bool = False
    phase_input: bool = True

    def noiseless(self) -> ObservationConfig:
        """The same scales without noise: what a policy sees from exact readings (the simulator's)."""
        return replace(self, noise_gravity=0.0, noise_ang_vel=0.0, noise_joint_pos=0.0, noise_joint_vel=0.0)

    def layout(self) -> list[tuple[str, int]]:
        """(segment name, size) in the order the actor observation concatenates them."""
        return [
            ("proprio", PROPRIO_DIM),
            ("command", COMMAND_DIM),
            *([("phase", PHASE_DIM)] if self.phase_input else []),
            ("last_action", ACTION_DIM),
            *([("frequency", FREQUENCY_DIM)] if self.frequency_input else []),
            ("history", PROPRIO_DIM * self.history_length),
        ]

    @property
    def policy_dim(self) -> int:
        """Size of the observation before the history (the actor's "policy" group)."""
        return sum(n for name, n in self.layout() if name != "history")

    @property
    def obs_dim(self) -> int:
        return sum(n for _, n in self.layout())

    def to_metadata(self) -> dict:
        """What an exported policy records about its observation, checked by the policy node."""
        return {
            "layout": [[name, size] for name, size in self.layout()],
            "history_length": self.history_length,
            "ang_vel_scale": self.ang_vel_scale,
            "joint_vel_scale": self.joint_vel_scale,
            "lin_vel_scale": self.lin_vel_scale,
            "yaw_rate_scale": self.yaw_rate_scale,
            **({"frequency_input": True} if self.frequency_input else {}),  # older files: absent, off
            **({"phase_input": False} if not self.phase_input else {}),  # older files: absent, on
        }


def gravity_in_body(quat_wxyz: np.ndarray) -> np.ndarray:
    """Unit gravity direction expressed in the body frame, (N, 4) wxyz quaternions -> (N, 3)."""
    q = np.asarray(quat_wxyz, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # R^T (0, 0, -1): minus the third row of the body-to-world rotation matrix.
    gx = -2.0 * (x * z - w * y)
    gy = -2.0 * (y * z + w * x)
    gz = -(1.0 - 2.0 * (x * x + y * y))
    return np.stack([gx, gy, gz], axis=-1)


def vector_in_body(quat_wxyz: np.ndarray, vec_world: np.ndarray) -> np.ndarray:
    """World-frame vectors (N, 3) expressed in the body frame of (N, 4) wxyz quaternions: R^T v."""
    q = np.asarray(quat_wxyz, dtype=float)
    w, x, y, z = (q[..., i] for i in range(4))
    rot = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)
    return np.einsum("...ji,...j->...i", rot, vec_world)


def proprio_state(
    gravity_b: np.ndarray,
    ang_vel_b: np.ndarray,
    joint_pos: np.ndarray,
    joint_vel: np.ndarray,
    config: ObservationConfig,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Scaled proprioceptive state s, (N, 30); noise is added when ``rng`` is given."""
    g = np.asarray(gravity_b, float)
    w = np.asarray(ang_vel_b, float)
    q = np.asarray(joint_pos, float) - DEFAULT_JOINT_POS
    qd = np.asarray(joint_vel, float)
    if rng is not None:
        g = g + rng.normal(0.0, config.noise_gravity, g.shape)
        w = w + rng.normal(0.0, config.noise_ang_vel, w.shape)
        q = q + rng.normal(0.0, config.noise_joint_pos, q.shape)
        qd = qd + rng.normal(0.0, config.noise_joint_vel, qd.shape)
    return np.concatenate([g, w * config.ang_vel_scale, q, qd * config.joint_vel_scale], axis=-1)


def scale_command(command: np.ndarray, config: ObservationConfig) -> np.ndarray:
    """(N, 3) command [v_x, v_y, omega_z] in SI units to observation units."""
    c = np.asarray(command, float)
    scale = np.array([config.lin_vel_scale, config.lin_vel_scale, config.yaw_rate_scale])
    return c * scale


class ObservationBuilder:
    """Builds the actor observation and keeps the proprioceptive history, batched over N envs."""

    def __init__(self, num_envs: int, config: ObservationConfig = ObservationConfig()):
        self.config = config
        self.num_envs = int(num_envs)
        self.history = np.zeros((self.num_envs, config.history_length, PROPRIO_DIM))

    def reset(self, env_ids: np.ndarray, s0: np.ndarray) -> None:
        """Fill the history of ``env_ids`` with their current state s0 (len(env_ids), 30)."""
        self.history[env_ids] = np.asarray(s0, float)[:, None, :]

    def build(
        self, s_t: np.ndarray, command: np.ndarray, phase: np.ndarray, last_action: np.ndarray,
        frequency: np.ndarray | None = None,
    ) -> np.ndarray:
        """Actor observation (N, obs_dim) at time t; then s_t enters the history.

        Args:
            s_t: (N, 30) proprioceptive state from ``proprio_state``.
            command: (N, 3) velocity command [v_x, v_y, omega_z] (m/s, m/s, rad/s).
            phase: (N, 8) phase signal (left out without ``config.phase_input``).
            last_action: (N, 12) previous raw policy output.
            frequency: (N,) gait frequency (Hz); required with ``config.frequency_input``,
                ignored without.
        """
        n = self.num_envs
        extra = []
        if self.config.frequency_input:
            if frequency is None:
                raise ValueError("this observation has the gait frequency (frequency_input): pass frequency")
            extra = [np.broadcast_to(np.asarray(frequency, float).reshape(-1, 1), (n, FREQUENCY_DIM))]
        obs = np.concatenate(
            [
                s_t,
                scale_command(command, self.config),
                *([phase] if self.config.phase_input else []),
                last_action,
                *extra,
                self.history.reshape(n, -1),
            ],
            axis=-1,
        )
        self.history[:, 1:] = self.history[:, :-1]
        self.history[:, 0] = s_t
        return obs
