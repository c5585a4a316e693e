"""Every column of Tables 6 and 7: the single gaits and EG (evaluation.controllers), the FSM
and the learned selector over training.multigait_env's frozen gait policies, convex MPC.

The FSM column is core.selection.GuardedFsm as the selector node runs it (Table 5 with its
guarded switch down, ``speed_guard`` on), one per robot, ticked every SELECTOR_PERIOD_S (the
selector node's 0.2 s period, the learned selector's too) on the command the robot is given
(noise included: the paper attributes the FSM's CoT spikes to the noisy command near Table 5's
edges) and the robot's mean forward speed over the last GUARD_WINDOW_S; the gait policies
cross-fade over PolicyConfig.switch_blend_s at a switch, as the policy node does. The selector
column (SelectorRollout) needs ``policies/selector.pt``; the convex MPC
(multigait_control.mpc.rollout.run_mpc, the 1 kHz simulator core, one robot per process, two
processes) runs Table 7's three commands only.
"""

from __future__ import annotations

from collections import deque
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from multigait_control.core.observation import PROPRIO_DIM
from multigait_control.core.policy_file import PolicyConfig
from multigait_control.core.selection import (
    DEFAULT_DECISION_FILTER,
    GUARD_WINDOW_S,
    DecisionFilter,
    DecisionFilterConfig,
    GuardedFsm,
    fsm_select,
)
from multigait_control.evaluation.controllers import (
    MULTIGAIT_SWEEP,
    Column,
    RunSpec,
    eg_columns,
    flat_size,
    policy_seeds,
    single_gait_columns,
)
from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS

#: The selector node's tick (s): nodes.selector's ``period`` default; the FSM decides this often.
SELECTOR_PERIOD_S = 0.2
ALL_KEYS = tuple(f"{g}_{f}" for g in GAIT_NAMES for f in GAITS[g].eval_frequencies) + ("fsm", "selector", "eg", "mpc")


class MultiGaitRollout:
    """MultiGaitEnv under gait commands from ``decide`` (the FSM's or the selector's), the
    Rollout of controllers; every robot starts in Table 5's gait for its command."""

    def __init__(self, bank, spec: RunSpec):
        from multigait_control.training.multigait_env import MultiGaitEnv, multigait_env_config

        n = len(spec.commands)
        cfg = multigait_env_config(bank, num_envs=n, num_models=1, nthread=spec.nthread, randomize=False,
                                   curriculum=False, projectile_rate=0.0, episode_length_s=spec.duration + 2.0,
                                   zero_command_prob=0.0, seed=spec.seed, init_noise=0.0,
                                   obs=replace(bank.config.obs.noiseless(), frequency_input=False),
                                   flat_size=flat_size(spec.commands, spec.duration))
        self.env = env = MultiGaitEnv(cfg, bank, terrain=spec.terrain)
        first = [fsm_select(v) for v in spec.commands]
        env.set_gait_command(np.arange(n), np.stack([c.weights for c in first]), np.stack([c.theta for c in first]))
        env.fixed_command = np.stack([spec.commands, np.zeros(n), np.zeros(n)], axis=1)
        env.fixed_frequency = np.array([c.frequency for c in first])
        env.spawn_pose = spec.spawn
        env.reset_idx(np.arange(n), first=True)
        if hasattr(env, "fade"):  # no cross-fade into the first step
            env.fade.reset(np.arange(n), env.gait_weights)
        else:
            bank.reset(np.arange(n), env.gait_weights, n)
        self.n, self.control_dt, self.t = n, cfg.control_dt, 0.0
        self.speeds = deque(maxlen=max(int(round(GUARD_WINDOW_S / cfg.control_dt)), 1))
        self.scale = np.array([cfg.obs.lin_vel_scale, cfg.obs.lin_vel_scale, cfg.obs.yaw_rate_scale])
        self.labels = [c.label for c in first]
        self.current = first

    def decide(self, command: np.ndarray) -> list:
        """The gait command (GaitCommand) of every robot for this tick."""
        raise NotImplementedError

    def step(self, command: np.ndarray) -> dict:
        env = self.env
        cmd = np.zeros((self.n, 3))
        cmd[:, 0] = command
        env.command[:] = cmd
        changed, weights, theta = [], [], []
        self.current = self.decide(command)
        for i, c in enumerate(self.current):
            if c.label != self.labels[i]:
                changed.append(i)
                weights.append(c.weights)
                theta.append(c.theta)
                self.labels[i] = c.label
        if changed:
            env.set_gait_command(np.array(changed), np.stack(weights), np.stack(theta))
        # the observation was built with the previous command: the policies see this one
        env.get_observations()["policy"][:, PROPRIO_DIM:PROPRIO_DIM + 3] = torch.as_tensor(cmd * self.scale,
                                                                                          dtype=torch.float32)
        _, _, _, extras = env.step_policies()
        ev = extras["eval"]
        self.t += self.control_dt
        self.speeds.append(ev["lin_vel_b"][:, 0].copy())
        return {"lin_vel_b": ev["lin_vel_b"], "fell": ev["fell"], "contact": ev["contact"], "swing": ev["swing"],
                "power_abs": ev["power_terms"]["abs"], "power_net": ev["power_terms"]["net_abs"], "mass": ev["mass"],
                "joint_vel": ev["joint_vel"], "pos": env.state[:, 1:4].copy(),
                "gait": np.argmax(env.gait_weights, axis=1)}

    def kick(self, ids: np.ndarray, dv: np.ndarray) -> None:
        vadr = 1 + self.env.nq
        self.env.state[ids, vadr:vadr + 2] += dv


class FsmRollout(MultiGaitRollout):
    """One GuardedFsm per robot every SELECTOR_PERIOD_S, on its command and its mean speed
    (module docstring)."""

    def __init__(self, bank, spec: RunSpec, guard: bool = True):
        super().__init__(bank, spec)
        self.fsm = [GuardedFsm(guard) for _ in range(self.n)]
        self.every = max(int(round(SELECTOR_PERIOD_S / self.control_dt)), 1)
        self.k = 0

    def decide(self, command: np.ndarray) -> list:
        self.k += 1
        if (self.k - 1) % self.every:
            return self.current
        measured = np.mean(self.speeds, axis=0) if len(self.speeds) == self.speeds.maxlen else None
        return [f.select(self.t, float(command[i]), None if measured is None else float(measured[i]))
                for i, f in enumerate(self.fsm)]


class SelectorRollout(MultiGaitRollout):
    """The learned selector (core.selection.LearnedSelector, as the node decodes it) every
    ``period_s`` of its metadata (5 Hz), on its observation as its training env builds it
    (core.selector_observation: the height map under the trunk, the command the robot is
    given, the gait observation's proprioceptive history, its previous decision), its
    decisions held by one core.selection.DecisionFilter per robot (``decision_filter``), as
    the node holds them."""

    def __init__(self, selector, bank, spec: RunSpec,
                 decision_filter: DecisionFilterConfig = DEFAULT_DECISION_FILTER):
        super().__init__(bank, spec)
        from multigait_control.core.selector_observation import SelectorObsConfig

        self.selector = selector
        self.obs_cfg = SelectorObsConfig(obs=replace(bank.config.obs, frequency_input=False))
        period = float(selector.metadata.get("period_s", self.obs_cfg.period_s))
        self.every = max(int(round(period / self.control_dt)), 1)
        self.k = 0
        self.filters = [DecisionFilter(replace(decision_filter, period_s=period)) for _ in range(self.n)]

    def decide(self, command: np.ndarray) -> list:
        from multigait_control.core.selector_observation import selector_observation
        from multigait_sim import terrain as T

        self.k += 1
        if (self.k - 1) % self.every:
            return self.current
        env = self.env
        qpos = env.state[:, 1:1 + env.nq]
        yaw = 2.0 * np.arctan2(qpos[:, 6], qpos[:, 3])
        hm = T.height_map(env.terrain, qpos[:, 0:3], yaw)
        prev_gait = np.array([GAIT_NAMES.index(c.active_gait) for c in self.current])
        prev_freq = np.array([c.frequency for c in self.current])
        obs = selector_observation(hm, env.command, env.obs_builder.history[:, :self.obs_cfg.history_length],
                                   prev_gait, prev_freq, self.obs_cfg)
        return [self.selector.select(o, f) for o, f in zip(obs, self.filters)]


def fsm_column(policy_dir: Path) -> Column:
    try:
        from multigait_control.training.multigait_env import GaitPolicyBank

        bank = GaitPolicyBank.from_dir(policy_dir)
    except Exception as exc:  # noqa: BLE001 - any missing piece makes the column not available
        return Column("fsm", "FSM", MULTIGAIT_SWEEP, available=False, reason=f"{type(exc).__name__}: {exc}")
    # a fresh bank per rollout: a bank that keeps each env's cross-fade sizes it to its env
    return Column("fsm", "FSM", MULTIGAIT_SWEEP, lambda spec: FsmRollout(GaitPolicyBank(bank.policies, bank.config),
                                                                         spec), tasks=("flat", "tsr", "safety"),
                  seed_label="policies/{walk,trot,gallop}.pt",
                  meta={"fsm": "GuardedFsm(guard=True), ticked every 0.2 s on the noisy command",
                        "switch_blend_s": PolicyConfig().switch_blend_s})


def selector_column(policy_dir: Path, decision_filter: DecisionFilterConfig = DEFAULT_DECISION_FILTER,
                    path: Path | None = None, label: str | None = None) -> Column:
    """The learned selector's column for ``path`` (default ``<policy_dir>/selector.pt``) over the
    gait policies of ``policy_dir``; not available without the file or when it was trained over
    other gait policies."""
    path = path or policy_dir / "selector.pt"
    if not path.exists():
        return Column("selector", "Ours (selector)", MULTIGAIT_SWEEP, available=False,
                      reason=f"no {path} (the selector is not trained yet)")
    try:
        from multigait_control.core.selection import LearnedSelector
        from multigait_control.training.multigait_env import GaitPolicyBank

        selector, bank = LearnedSelector(path), GaitPolicyBank.from_dir(policy_dir)
    except Exception as exc:  # noqa: BLE001
        return Column("selector", "Ours (selector)", MULTIGAIT_SWEEP, available=False,
                      reason=f"{type(exc).__name__}: {exc}")
    mismatch = selector.gait_policy_mismatch(policy_dir)
    if mismatch:  # a column of other gait policies than the selector learned over is not ours
        return Column("selector", "Ours (selector)", MULTIGAIT_SWEEP, available=False,
                      reason=f"{path.name} was trained over other gait policies than {mismatch}")
    return Column("selector", "Ours (selector)", MULTIGAIT_SWEEP,
                  lambda spec: SelectorRollout(selector, GaitPolicyBank(bank.policies, bank.config), spec,
                                               decision_filter),
                  tasks=("flat", "tsr", "safety"), seed_label=label or path.name,
                  meta={"selector": str(path), "switch_blend_s": PolicyConfig().switch_blend_s,
                        "decision_filter": decision_filter.label})


def selector_columns(policy_dir: Path, decision_filter: DecisionFilterConfig = DEFAULT_DECISION_FILTER) -> list[Column]:
    """The learned selector's column for each of its seed files (``selector.pt``,
    ``selector_seed2.pt``, ...; controllers.policy_seeds), each over ``policy_dir``'s gait policies."""
    files = policy_seeds(policy_dir, "selector")
    if len(files) <= 1:
        return [selector_column(policy_dir, decision_filter)]
    return [selector_column(policy_dir, decision_filter, f, f"seed{k + 1}:{f.name}") for k, f in enumerate(files)]


def _mpc_one(args: tuple[float, float, int, float]) -> dict:
    from multigait_control.mpc.rollout import run_mpc, summarize

    speed, duration, seed, settle = args
    tr = run_mpc(speed, duration + settle, seed=seed)
    s = summarize(tr, skip=settle)
    return {"tracking_rmse": s["rmse"], "cot": s["cot"], "cot_net": s["cot_net"], "mean_speed": s["mean_speed"],
            "failure_rate": float(s["fell"]) / duration, "fell_at": tr["fell_at"], "wall_s": round(tr["wall_s"], 1)}


def run_mpc_flat(speeds: tuple[float, ...], duration: float, settle: float, seed: int, workers: int = 2) -> dict:
    """The RMSE trials for convex MPC: each speed on its own 1 kHz Simulator, ``workers`` processes.
    The command ramps from 0 over run_mpc's first second, which ``settle`` (s) leaves out."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        res = list(pool.map(_mpc_one, [(v, duration, seed + i, settle) for i, v in enumerate(speeds)]))
    return {"seed": seed, "sweep": {"command": []}, "rmse": {str(v): r for v, r in zip(speeds, res, strict=True)},
            "feasible_range": None, "feasibility_criteria": [], "cot_avg": None, "cot_net_avg": None}


def mpc_column() -> Column:
    try:
        from multigait_control.mpc.rollout import run_mpc, summarize  # noqa: F401
    except Exception as exc:  # noqa: BLE001
        return Column("mpc", "Convex MPC", None, available=False, reason=f"no MPC rollout ({exc})")
    return Column("mpc", "Convex MPC", None, tasks=("mpc",), seed_label="mpc.rollout.run_mpc",
                  meta={"core": "multigait_sim.core.Simulator at 1 kHz, pure torques"})


def all_columns(policy_dir: Path, decision_filter: DecisionFilterConfig = DEFAULT_DECISION_FILTER) -> list[Column]:
    return single_gait_columns(policy_dir) + [fsm_column(policy_dir), *selector_columns(policy_dir, decision_filter),
                                              *eg_columns(policy_dir), mpc_column()]


def table7_ours(cols: list[Column]) -> str:
    """Table 7's "ours": the learned selector where it runs, else the FSM."""
    return "selector" if any(c.key == "selector" and c.available for c in cols) else "fsm"
