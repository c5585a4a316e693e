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

from collections import deque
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
        history: (N, h, 30) proprioceptive states, newest first.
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

    ``add_state(stamp, q, qd, quat_wxyz, ang_vel_b)`` takes a joint-state reading with the IMU
    of its instant (stamp s; rad, rad/s, wxyz, rad/s) and keeps one proprioceptive state per
    control period (the first reading in each ``control_dt`` slot, as the 50 Hz policy
    samples it), noise-free; ``set_height_map(values, stamp)`` takes a /height_map (91,), its
    stamp (s) or None for a publisher that sends none. Time going back (a restarted sim)
    starts both over. ``decided(gait, f)`` records the decision that becomes the next
    observation's previous action.

    ``observation(command, t)`` (obs_dim,) is the observation of the tick at sim time ``t``
    (s): the ``history_length`` newest states stamped at or before t and the newest height map
    stamped at or before t, so a reading that is already there for a later instant (the
    lock-step sim runs up to the policy's gait delay ahead) never enters it; ``t`` None takes
    the newest of each. ``ready(t)`` says whether it has them; ``missing(t)`` names what the
    tick at t still lacks of its own instant, which a lock-step tick waits for.
    """

    #: States kept beyond the history: the readings that may arrive ahead of a tick.
    SLACK = 16

    def __init__(self, config: SelectorObsConfig = SelectorObsConfig(), control_dt: float = 0.02):
        self.config, self.control_dt = config, control_dt
        self.states: deque[tuple[int, np.ndarray]] = deque(maxlen=config.history_length + self.SLACK)
        self.height_maps: deque[tuple[float | None, np.ndarray]] = deque(maxlen=4)
        self.prev_gait, self.prev_frequency = 1, GAITS["trot"].frequency
        self.decisions = 0

    def _slot(self, t: float) -> int:
        return int(np.floor(t / self.control_dt + 1e-6))

    @property
    def count(self) -> int:
        """States kept since the last restart (at most history_length + SLACK)."""
        return len(self.states)

    @property
    def height_map(self) -> np.ndarray | None:
        """The newest height map (91,), or None."""
        return self.height_maps[-1][1] if self.height_maps else None

    def add_state(self, stamp: float, q, qd, quat_wxyz, ang_vel_b) -> None:
        from multigait_control.core.observation import gravity_in_body, proprio_state

        slot = self._slot(stamp)
        if self.states and slot < self.states[-1][0]:
            self.states.clear()
            # drop the old run's height maps; the restarted run's own may have come first
            self.height_maps = deque([h for h in self.height_maps if h[0] is None or h[0] <= stamp + 1e-6],
                                     maxlen=self.height_maps.maxlen)
        if self.states and slot == self.states[-1][0]:
            return
        s = proprio_state(gravity_in_body(np.asarray(quat_wxyz, float)[None]), np.asarray(ang_vel_b, float)[None],
                          np.asarray(q, float)[None], np.asarray(qd, float)[None], self.config.obs)[0]
        if np.all(np.isfinite(s)):
            self.states.append((slot, s))

    def set_height_map(self, values, stamp: float | None = None) -> None:
        v = np.asarray(values, float).ravel()
        if v.shape != (self.config.height_map_size,) or not np.all(np.isfinite(v)):
            return
        last = self.height_maps[-1][0] if self.height_maps else None
        if stamp is not None and last is not None and stamp < last - 1e-9:
            self.height_maps.clear()
        self.height_maps.append((stamp, v))

    def _history(self, t: float | None) -> np.ndarray | None:
        """(1, h, 30) newest first, of the states stamped at or before t; None if too few."""
        limit = None if t is None else self._slot(t)
        kept = [s for slot, s in reversed(self.states) if limit is None or slot <= limit][: self.config.history_length]
        return np.stack(kept)[None] if len(kept) == self.config.history_length else None

    def _height_map(self, t: float | None) -> np.ndarray | None:
        for stamp, v in reversed(self.height_maps):
            if t is None or stamp is None or stamp <= t + 1e-6:
                return v
        return None

    def ready(self, t: float | None = None) -> bool:
        return self._height_map(t) is not None and self._history(t) is not None

    def missing(self, t: float) -> str:
        """What of instant t (s) the inputs lack: '' when they have it, else the topics'
        names. A height map without a stamp cannot be told apart and is never waited for."""
        lacks = []
        if not self.states or self.states[-1][0] < self._slot(t):
            lacks.append("/joint_states and /imu")
        stamps = [s for s, _ in self.height_maps]
        if not stamps or (stamps[-1] is not None and stamps[-1] < t - 1e-6):
            lacks.append("/height_map")
        return " and ".join(lacks)

    def decided(self, gait_index: int, frequency: float) -> None:
        self.prev_gait, self.prev_frequency = int(gait_index), float(frequency)
        self.decisions += 1

    def observation(self, command, t: float | None = None) -> np.ndarray:
        history, hm = self._history(t), self._height_map(t)
        if history is None or hm is None:
            raise ValueError(f"no observation at t={t}: a height map and {self.config.history_length} states "
                             "at or before it are needed (ready())")
        return selector_observation(hm[None], np.asarray(command, float)[None], history,
                                    np.array([self.prev_gait]), np.array([self.prev_frequency]), self.config)[0]
