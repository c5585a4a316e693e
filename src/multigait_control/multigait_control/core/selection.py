"""ROS-free gait selection: the FSM of Table 5 (with its guarded switch down), fixed gaits,
the learned selector.

All selectors map the current (filtered) velocity command and robot state to a
GaitCommand (one-hot weights w and theta, eq. 1). The velocity command's filtering is
core.commands.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import FSM_TABLE, GAIT_NAMES, GAITS, SPEED_MAX, SPEED_MIN

#: Seconds of measured forward speed that the FSM's downshift guard averages: a stride at
#: 2 Hz, over which a gait's speed oscillates.
GUARD_WINDOW_S = 0.5


def _band(speed: float) -> int:
    v = float(np.clip(abs(speed), SPEED_MIN, np.nextafter(SPEED_MAX, 0.0)))
    for i, band in enumerate(FSM_TABLE):
        if band.low <= v < band.high:
            return i
    raise AssertionError("Table 5 covers its own range")  # pragma: no cover


def _band_of(cmd: GaitCommand) -> int | None:
    """The Table 5 band of a gait command: its row, or for a gait at its faster evaluation
    frequency (trot 2.4 Hz, walk 1.6 Hz) the gait's top row; None for anything else."""
    for i, band in enumerate(FSM_TABLE):
        if band.gait == cmd.active_gait and abs(band.frequency - cmd.frequency) < 1e-6:
            return i
    rows = [i for i, band in enumerate(FSM_TABLE) if band.gait == cmd.active_gait]
    if rows and abs(GAITS[cmd.active_gait].eval_frequencies[1] - cmd.frequency) < 1e-6:
        return rows[-1]
    return None


def _same(cmd: GaitCommand, band) -> bool:
    return cmd.active_gait == band.gait and abs(cmd.frequency - band.frequency) < 1e-6


def fsm_select(speed: float) -> GaitCommand:
    """Table 5 exactly: gait and frequency for the forward speed |v_x| (m/s)."""
    band = FSM_TABLE[_band(speed)]
    return GaitCommand.for_gait(band.gait, band.frequency)


#: Longest a switch down to another gait waits for the robot to slow into that gait's row (s).
#: A gallop commanded inside the trot's row can settle above it (2.4 Hz at 0.4 / 0.7 m/s ran
#: 0.89 / 1.05 m/s), so the wait ends; the robot then runs at a settled speed, not braking.
GUARD_MAX_HOLD_S = 2.0


class GuardedFsm:
    """Table 5 with a guarded switch down, over one selector's ticks.

    ``select(t, speed, measured)``: tick time t (s), the forward command (m/s) and the robot's
    mean forward speed (m/s, SpeedWindow.mean; None: unknown, then Table 5) -> GaitCommand.

    A switch up, or between the rows of one gait, is Table 5's. A switch down to another gait
    G (the top row k of G at or above the command's row) waits while the robot's |v| is at
    or above row k's top: the current gait stays, in its row for |v|. Once |v| is below it G
    takes over at row k's frequency; if the robot is still above it after
    ``max_hold_s``, G takes over at its faster evaluation frequency (trot 2.4 Hz, walk
    1.6 Hz: feasible to 2.5 and 0.9 m/s) and goes to row k's frequency once |v| is in row k.
    Why: after a step down the gallop still ran 1.3-1.5 m/s when the command crossed 0.85 m/s,
    and the trot 1.2 Hz (feasible to 1.3 m/s) that Table 5 switches to there fell; handed to
    it at 1.0-1.1 m/s after a 2 s wait it still fell, at 2.4 Hz it did not (see
    evaluation.command_steps). ``guard=False`` is Table 5 exactly. Time going back (a
    restarted sim) starts over.
    """

    def __init__(self, guard: bool = True, max_hold_s: float = GUARD_MAX_HOLD_S):
        self.guard = guard
        self.max_hold_s = max_hold_s
        self.reset()

    def reset(self) -> None:
        self.current: GaitCommand | None = None
        #: tick time (s) since which a switch down to another gait has waited; None: not waiting
        self.waiting_since: float | None = None
        self._last_t: float | None = None

    def select(self, t: float, speed: float, measured: float | None) -> GaitCommand:
        if self._last_t is not None and t < self._last_t - 1e-9:
            self.reset()
        self._last_t = t
        cmd, waiting = self._select(t, speed, measured)
        if not waiting:
            self.waiting_since = None
        self.current = cmd
        return cmd

    def _select(self, t: float, speed: float, measured: float | None) -> tuple[GaitCommand, bool]:
        table5 = fsm_select(speed)
        now = _band_of(self.current) if self.current is not None else None
        i = _band(speed)
        if not self.guard or measured is None or now is None or i > now:
            return table5, False
        v = abs(measured)
        gait = self.current.active_gait
        if FSM_TABLE[i].gait == gait:
            # within one gait: a faster-frequency variant stays until the robot is in the row
            fast = i == now and not _same(self.current, FSM_TABLE[now])
            return (self.current if fast and v >= FSM_TABLE[i].high else table5), False
        k = max(j for j in range(i, now + 1) if FSM_TABLE[j].gait != gait)
        g = FSM_TABLE[k].gait
        if v < FSM_TABLE[k].high:
            return GaitCommand.for_gait(g, FSM_TABLE[k].frequency), False
        if self.waiting_since is None:
            self.waiting_since = t
        if t - self.waiting_since >= self.max_hold_s - 1e-9:
            return GaitCommand.for_gait(g, GAITS[g].eval_frequencies[1]), False
        hold = FSM_TABLE[min(now, max(i, _band(v)))]
        if hold.gait == gait and _same(self.current, FSM_TABLE[now]):
            return GaitCommand.for_gait(hold.gait, hold.frequency), True
        return self.current, True


class SpeedWindow:
    """The robot's measured forward speed (m/s, body x) by stamp (s, sim or wall time), for the
    FSM's downshift guard: ``mean(until)`` is the mean over the GUARD_WINDOW_S up to ``until``."""

    def __init__(self, window_s: float = GUARD_WINDOW_S):
        self.window_s = window_s
        self.samples: list[tuple[float, float]] = []

    def add(self, stamp: float, vx: float) -> None:
        if not (np.isfinite(stamp) and np.isfinite(vx)):
            return
        if self.samples and stamp < self.samples[-1][0] - 0.5:
            self.samples.clear()  # a restarted sim: time went back
        self.samples.append((float(stamp), float(vx)))
        del self.samples[:-200]

    @property
    def latest(self) -> float | None:
        """Stamp of the newest sample (s), None before the first."""
        return self.samples[-1][0] if self.samples else None

    @property
    def latest_speed(self) -> float | None:
        """The newest sample's speed (m/s), None before the first."""
        return self.samples[-1][1] if self.samples else None

    def covers(self, until: float, eps: float = 1e-6) -> bool:
        """Whether the samples reach back a whole window before ``until`` (s), so that ``mean``
        averages over strides, not over the few samples a just-started listener has."""
        return bool(self.samples) and self.samples[0][0] <= until - self.window_s + eps

    def mean(self, until: float, eps: float = 1e-6) -> float | None:
        """Mean speed (m/s) over samples stamped in (until - window_s, until]; None if there are none."""
        v = [x for t, x in self.samples if until - self.window_s + eps < t <= until + eps]
        return float(np.mean(v)) if v else None


def fixed_select(gait: str, frequency: float | None) -> GaitCommand:
    """A Table 4 gait at ``frequency`` Hz (non-positive: its nominal frequency)."""
    if gait not in GAITS:
        raise ValueError(f"unknown gait {gait!r}; expected one of {', '.join(GAIT_NAMES)}")
    return GaitCommand.for_gait(gait, frequency if frequency and frequency > 0 else None)


#: The metadata format of an exported selector (training.selector_runner.export_selector).
SELECTOR_FORMAT = "multigait-selector/1"


def _file_sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class DecisionFilterConfig:
    """How the learned selector's decisions are held at deployment (``DecisionFilter``).

    Attributes:
        margin: logits; another gait takes over only when its logit leads the held gait's by
            more than this (0: the arg-max).
        min_dwell_s: s; a gait is held at least this long before another can take over.
        frequency_smoothing: in (0, 1]; each decision the held gait's frequency moves this
            fraction of the way to the selector's (1: the selector's own).
        period_s: s between decisions (the selector's 5 Hz).
    """

    margin: float = 0.0
    min_dwell_s: float = 0.0
    frequency_smoothing: float = 1.0
    period_s: float = 0.2

    def __post_init__(self):
        if self.margin < 0 or self.min_dwell_s < 0 or not 0 < self.frequency_smoothing <= 1 or self.period_s <= 0:
            raise ValueError(f"decision filter needs margin >= 0, min_dwell_s >= 0, frequency_smoothing in "
                             f"(0, 1] and period_s > 0, got {self}")

    @classmethod
    def parse(cls, text: str) -> DecisionFilterConfig:
        """``"none"`` or ``"margin:min_dwell_s:frequency_smoothing"`` (a command-line form)."""
        if text == "none":
            return cls()
        try:
            m, d, a = (float(x) for x in text.split(":"))
        except ValueError:
            raise ValueError(f"decision filter {text!r}: want 'none' or 'margin:min_dwell_s:frequency_smoothing'") \
                from None
        return cls(margin=m, min_dwell_s=d, frequency_smoothing=a)

    @property
    def label(self) -> str:
        return f"{self.margin:g}:{self.min_dwell_s:g}:{self.frequency_smoothing:g}"


#: The stack's filter (docs/experiments/2026-12-24-selector-decision-filter.md): without it the
#: adopted selector flips trot <-> gallop 88-128 times per 40 s at 0.48-0.66 m/s and moves its
#: frequency by about 0.3 Hz at every decision; held 1 s and smoothed, 15-31 times, for a union
#: CoT 0.3 % higher and a tracking RMSE 0.06 m/s higher at 0.42-0.84 m/s.
DEFAULT_DECISION_FILTER = DecisionFilterConfig(min_dwell_s=1.0, frequency_smoothing=0.3)


def dwell_decisions(config: DecisionFilterConfig) -> int:
    """Decisions a gait is held at least under ``config``."""
    return max(int(round(config.min_dwell_s / config.period_s)), 0)


def hold_decisions(want_gait: np.ndarray, want_frequency: np.ndarray, stay_frequency: np.ndarray, gait: np.ndarray,
                   frequency: np.ndarray, held: np.ndarray, config: DecisionFilterConfig,
                   lead: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One decision of DecisionFilterConfig's filter for N robots (DecisionFilter's and the
    selector training env's).

    Args:
        want_gait, want_frequency: (N,) the selector's gait index and its frequency (Hz).
        stay_frequency: (N,) the selector's frequency (Hz) for the held gait.
        gait, frequency, held: (N,) the held gait (< 0: none yet, the first decision is free),
            its frequency (Hz) and how many decisions it has run.
        lead: (N,) logits by which want_gait leads the held gait (None: no margin applies, as
            for a sampled action).
    Returns: the new (gait, frequency, held), each (N,).
    """
    want_gait, gait, held = np.asarray(want_gait, int), np.asarray(gait, int), np.asarray(held, int)
    frequency = np.asarray(frequency, float)
    ok = np.ones(len(gait), bool) if lead is None else np.asarray(lead, float) > config.margin
    switch = (gait < 0) | ((want_gait != gait) & ok & (held >= dwell_decisions(config)))
    smoothed = frequency + config.frequency_smoothing * (np.asarray(stay_frequency, float) - frequency)
    return (np.where(switch, want_gait, gait), np.where(switch, want_frequency, smoothed),
            np.where(switch, 1, held + 1))


class DecisionFilter:
    """One robot's decision filter (DecisionFilterConfig, hold_decisions) over the selector's outputs.

    ``__call__(out)``: the module's output (6,: gait logits, frequency per gait in Hz) ->
    (gait index, frequency Hz) held. The first decision after ``reset()`` is the arg-max.
    """

    def __init__(self, config: DecisionFilterConfig = DEFAULT_DECISION_FILTER):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.gait = -1
        self.frequency = 0.0
        self.held = 0

    def __call__(self, out: np.ndarray) -> tuple[int, float]:
        logits, freqs = np.asarray(out[:3], float), np.asarray(out[3:], float)
        want = int(np.argmax(logits))
        cur = want if self.gait < 0 else self.gait
        g, f, h = hold_decisions([want], [freqs[want]], [freqs[cur]], [self.gait], [self.frequency], [self.held],
                                 self.config, lead=[logits[want] - logits[cur]])
        self.gait, self.frequency, self.held = int(g[0]), float(f[0]), int(h[0])
        return self.gait, self.frequency


class LearnedSelector:
    """The RL gait selector psi (eq. 1) from a TorchScript file with metadata (format SELECTOR_FORMAT).

    Input: the observation of core.selector_observation (layout in the metadata, checked
    against SelectorObsConfig's); output: [gait logits (3), frequency per gait (3, Hz)].
    ``select(obs)`` -> the GaitCommand of the arg-max gait at its frequency (offsets and duty
    from Table 4). ``gait_policy_mismatch(policy_dir)`` names the gait policy files whose
    sha256 differs from those the selector was trained over ("" when all match).
    """

    def __init__(self, path: Path | str):
        import torch

        from multigait_control.core.policy_file import read_metadata
        from multigait_control.core.selector_observation import SelectorObsConfig

        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(
                f"learned selector mode needs {path}, which does not exist yet "
                "(train it, or use mode:=fsm or mode:=fixed)"
            )
        # the gait policies' file mechanism: TorchScript with metadata.json among its extra files
        self.module, self.metadata = read_metadata(path)
        self.module.eval()
        if self.metadata.get("format") != SELECTOR_FORMAT:
            fmt = self.metadata.get("format")
            raise ValueError(f"{path}: metadata format {fmt!r}, expected {SELECTOR_FORMAT!r}")
        self.config = SelectorObsConfig(history_length=int(self.metadata["observation"]["history_length"]))
        want = self.config.to_metadata()
        got = self.metadata["observation"]
        diffs = [k for k in want if json.loads(json.dumps(want[k])) != got.get(k)]
        if diffs or int(self.metadata["obs_dim"]) != self.config.obs_dim:
            raise ValueError(f"{path}: observation differs from core.selector_observation's in {diffs or ['obs_dim']}")
        self.obs_dim = self.config.obs_dim
        self.path = path
        self.torch = torch

    def gait_policy_mismatch(self, policy_dir: Path | str) -> str:
        trained = self.metadata.get("gait_policies", {})
        bad = []
        for g in GAIT_NAMES:
            f = Path(policy_dir) / f"{g}.pt"
            if g not in trained or not f.exists() or _file_sha256(f) != trained[g]:
                bad.append(f.name)
        return ", ".join(bad)

    def outputs(self, obs: np.ndarray) -> np.ndarray:
        """The module's output (6,) for one observation (obs_dim,)."""
        obs = np.asarray(obs, np.float32)
        if obs.shape != (self.obs_dim,):
            raise ValueError(f"selector observation must have {self.obs_dim} entries, got {obs.shape}")
        with self.torch.inference_mode():
            return self.module(self.torch.as_tensor(obs)[None])[0].numpy()

    def select(self, obs: np.ndarray, decisions: DecisionFilter | None = None) -> GaitCommand:
        """The GaitCommand for one observation: the arg-max gait at its frequency, or what
        ``decisions`` (one robot's DecisionFilter, its state kept across calls) holds."""
        from multigait_control.core.selector_observation import gait_command

        out = self.outputs(obs)
        if decisions is None:
            g = int(np.argmax(out[:3]))
            return gait_command(g, float(out[3 + g]))
        g, f = decisions(out)
        return gait_command(g, f)


def learned_selector_available(policy_dir: Path | str) -> tuple[LearnedSelector | None, str]:
    """The learned selector at ``<policy_dir>/selector.pt`` when it loads and was trained over
    the gait policy files installed there, else (None, why not)."""
    path = Path(policy_dir) / "selector.pt"
    if not path.exists():
        return None, f"{path} does not exist"
    try:
        sel = LearnedSelector(path)
    except (ValueError, KeyError) as exc:
        return None, str(exc)
    bad = sel.gait_policy_mismatch(policy_dir)
    if bad:
        return None, f"{path} was trained over other gait policies than the installed {bad}"
    return sel, ""
