"""The learned gait selector's observation and action (eq. 1), shared by its training env and the node.

Observation (SelectorObsConfig.layout order), per robot:
    [height_map (91): trunk height above the ground (m) on multigait_sim.terrain's
         HEIGHT_MAP_XS x HEIGHT_MAP_YS grid, row-major (y rows, x columns), what the sim
         publishes on /height_map,
     command (3): [v_x, v_y, omega_z] scaled as the gait policies' (core.observation.scale_command),
     proprio_history (h x 30): s_t, s_{t-1}, ..., s_{t-h+1} (newest first) at the 50 Hz control
         rate, core.observation.proprio_state,
     previous_action (4): the selector's previous decision theta_{t-1}: one-hot gait (3) and
         its frequency (Hz)]

Action: a gait (one of GAIT_NAMES; the one-hot w) and its frequency f (Hz) within that
gait's range FREQUENCY_RANGES (Table 4's two evaluated frequencies, Table 6, the range each
policy was trained over). Phase offsets and duty cycles stay at Table 4's values
(``gait_command``). A selector module maps the observation (N, D) to [logits (3),
frequency per gait (3, Hz)]; the gait is the arg-max of the logits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from multigait_control.core.observation import PROPRIO_DIM, ObservationConfig, scale_command
from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS

#: Per gait, the frequency range (Hz) the selector chooses from (Table 4 / Table 6).
FREQUENCY_RANGES: dict[str, tuple[float, float]] = {g: GAITS[g].eval_frequencies for g in GAIT_NAMES}
HEIGHT_MAP_SHAPE = (7, 13)  # (ny, nx) of multigait_sim.terrain.HEIGHT_MAP_YS / _XS
PREVIOUS_ACTION_DIM = len(GAIT_NAMES) + 1


@dataclass(frozen=True)
class SelectorObsConfig:
    """The selector's observation.

    Attributes:
        history_length: h, proprioceptive states (50 Hz) in the observation (Table 1: 25).
        height_map_size: entries of the height map (ny x nx of the /height_map grid).
        obs: the gait policies' observation scales (command and proprioceptive state).
        period_s: the selector's decision period (s), 5 Hz.
    """

    history_length: int = 25
    height_map_size: int = HEIGHT_MAP_SHAPE[0] * HEIGHT_MAP_SHAPE[1]
    obs: ObservationConfig = field(default_factory=ObservationConfig)
    period_s: float = 0.2

    def layout(self) -> list[tuple[str, int]]:
        return [("height_map", self.height_map_size), ("command", 3),
                ("proprio_history", PROPRIO_DIM * self.history_length), ("previous_action", PREVIOUS_ACTION_DIM)]

    @property
    def obs_dim(self) -> int:
        return sum(n for _, n in self.layout())

    def to_metadata(self) -> dict:
        return {"layout": [[k, n] for k, n in self.layout()], "history_length": self.history_length,
                "period_s": self.period_s, "lin_vel_scale": self.obs.lin_vel_scale,
                "yaw_rate_scale": self.obs.yaw_rate_scale, "ang_vel_scale": self.obs.ang_vel_scale,
                "joint_vel_scale": self.obs.joint_vel_scale, "gait_order": list(GAIT_NAMES),
                "frequency_ranges": {g: list(r) for g, r in FREQUENCY_RANGES.items()}}


class ProprioHistory:
    """The last ``length`` proprioceptive states (N, length, 30), newest first."""

    def __init__(self, num_envs: int, length: int):
        self.states = np.zeros((int(num_envs), int(length), PROPRIO_DIM))
        self.filled = np.zeros(int(num_envs), bool)

    def reset(self, env_ids, s0: np.ndarray) -> None:
        """Fill the history of ``env_ids`` with s0 (len(env_ids), 30)."""
        self.states[env_ids] = np.asarray(s0, float)[:, None, :]
        self.filled[env_ids] = True

    def push(self, s: np.ndarray) -> None:
        """Add the newest states s (N, 30); an env never filled is filled with it."""
        s = np.asarray(s, float)
        if not self.filled.all():
            new = np.flatnonzero(~self.filled)
            self.reset(new, s[new])
        self.states[:, 1:] = self.states[:, :-1]
        self.states[:, 0] = s


def previous_action(gait_index: np.ndarray, frequency: np.ndarray) -> np.ndarray:
    """The previous-action segment (N, 4): one-hot gait (3) and frequency (Hz)."""
    gait_index = np.asarray(gait_index, int)
    out = np.zeros((len(gait_index), PREVIOUS_ACTION_DIM))
    out[np.arange(len(gait_index)), gait_index] = 1.0
    out[:, -1] = frequency
    return out


def selector_observation(height_map: np.ndarray, command: np.ndarray, history: np.ndarray,
                         prev_gait: np.ndarray, prev_frequency: np.ndarray,
                         config: SelectorObsConfig = SelectorObsConfig()) -> np.ndarray:
    """The observation (N, obs_dim) in the module docstring's layout.

    Args:
        height_map: (N, ny, nx) or (N, ny * nx) m, as multigait_sim.terrain.height_map.
        command: (N, 3) [v_x, v_y, omega_z] (m/s, m/s, rad/s).
        history: (N, h, 30) proprioceptive states, newest first (ProprioHistory.states).
        prev_gait: (N,) index into GAIT_NAMES of the previous decision; prev_frequency: (N,) Hz.
    """
    n = len(command)
    hm = np.asarray(height_map, float).reshape(n, -1)
    if hm.shape[1] != config.height_map_size or history.shape[1:] != (config.history_length, PROPRIO_DIM):
        raise ValueError(f"height map {hm.shape[1]} (want {config.height_map_size}) or history "
                         f"{history.shape[1:]} (want ({config.history_length}, {PROPRIO_DIM})) of the wrong size")
    return np.concatenate([hm, scale_command(command, config.obs), history.reshape(n, -1),
                           previous_action(prev_gait, prev_frequency)], axis=1)


def frequency_of(gait_index: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Frequency (Hz) for a normalised u in [-1, 1] (clipped) within each gait's range."""
    lo = np.array([FREQUENCY_RANGES[g][0] for g in GAIT_NAMES])[gait_index]
    hi = np.array([FREQUENCY_RANGES[g][1] for g in GAIT_NAMES])[gait_index]
    return lo + (np.clip(u, -1.0, 1.0) + 1.0) * 0.5 * (hi - lo)


def normalised_frequency(gait_index: np.ndarray, frequency: np.ndarray) -> np.ndarray:
    """frequency_of's inverse: u in [-1, 1] (clipped) for a frequency (Hz) of each gait's range."""
    lo = np.array([FREQUENCY_RANGES[g][0] for g in GAIT_NAMES])[gait_index]
    hi = np.array([FREQUENCY_RANGES[g][1] for g in GAIT_NAMES])[gait_index]
    return np.clip(2.0 * (np.asarray(frequency, float) - lo) / (hi - lo) - 1.0, -1.0, 1.0)


def gait_command(gait_index: int, frequency: float) -> GaitCommand:
    """The GaitCommand of a decision: Table 4's offsets and duty, the chosen frequency clipped to its range."""
    g = GAIT_NAMES[int(gait_index)]
    lo, hi = FREQUENCY_RANGES[g]
    return GaitCommand.for_gait(g, float(np.clip(frequency, lo, hi)))


class LiveSelectorInputs:
    """The selector's observation from live readings (the node): one robot.

    ``add_state(stamp, q, qd, quat_wxyz, ang_vel_b)`` takes a joint-state reading with the
    latest IMU (stamp s; rad, rad/s, wxyz, rad/s) and keeps one proprioceptive state per
    control period (the first reading in each ``control_dt`` slot, as the 50 Hz policy
    samples it), noise-free; time going back (a restarted sim) starts the history over.
    ``height_map`` (91,) is the last /height_map; ``decided(gait, f)`` records the decision that
    becomes the next observation's previous action. ``observation(command)`` (obs_dim,) once
    ``ready`` (a height map and a full history).
    """

    def __init__(self, config: SelectorObsConfig = SelectorObsConfig(), control_dt: float = 0.02):
        self.config, self.control_dt = config, control_dt
        self.history = ProprioHistory(1, config.history_length)
        self.count = 0
        self.last_slot: int | None = None
        self.height_map: np.ndarray | None = None
        self.prev_gait, self.prev_frequency = 1, GAITS["trot"].frequency
        self.decisions = 0

    def add_state(self, stamp: float, q, qd, quat_wxyz, ang_vel_b) -> None:
        from multigait_control.core.observation import gravity_in_body, proprio_state

        slot = int(np.floor(stamp / self.control_dt + 1e-6))
        if self.last_slot is not None and slot < self.last_slot:
            self.history = ProprioHistory(1, self.config.history_length)
            self.count, self.last_slot = 0, None
        if self.last_slot is not None and slot == self.last_slot:
            return
        s = proprio_state(gravity_in_body(np.asarray(quat_wxyz, float)[None]), np.asarray(ang_vel_b, float)[None],
                          np.asarray(q, float)[None], np.asarray(qd, float)[None], self.config.obs)
        if np.all(np.isfinite(s)):
            self.history.push(s)
            self.count += 1
            self.last_slot = slot

    def set_height_map(self, values) -> None:
        v = np.asarray(values, float).ravel()
        if v.shape == (self.config.height_map_size,) and np.all(np.isfinite(v)):
            self.height_map = v

    @property
    def ready(self) -> bool:
        return self.height_map is not None and self.count >= self.config.history_length

    def decided(self, gait_index: int, frequency: float) -> None:
        self.prev_gait, self.prev_frequency = int(gait_index), float(frequency)
        self.decisions += 1

    def observation(self, command) -> np.ndarray:
        return selector_observation(self.height_map[None], np.asarray(command, float)[None], self.history.states,
                                    np.array([self.prev_gait]), np.array([self.prev_frequency]), self.config)[0]
