"""The columns of Tables 6 and 7 behind one small interface, so each protocol runs any of them.

A ``Column`` names a controller (a single-gait policy at one frequency, the FSM, the learned
selector, EG, convex MPC), the commands its sweep covers, and builds a ``Rollout``: N robots
stepped together, one forward command each. ``Rollout.step(command)`` takes the (N,) forward
commands (m/s; what the controller is given, noise included) and returns the step's readings:

    lin_vel_b (N, 3) m/s body frame, fell (N,) bool, contact (N, 4) bool, swing (N, 4) the
    schedule's expected swing (None for a controller without one), power_abs (N,) W
    sum_j |q_dot_j tau_j| and power_net (N,) W |q_dot^T tau| (both averaged over the physics
    substeps), mass (N,) kg, joint_vel (N, 12) rad/s, pos (N, 3) m world trunk position,
    gait (N,) int the active gait (an index into GAIT_NAMES; -1 for none)

``Rollout.kick(ids, dv)`` adds a (k, 2) world-frame velocity (m/s) to those robots' trunks
(the projectile course). A column whose controller is missing (no policy file, no MPC
module, no multigait environment yet) is built with ``available=False`` and a ``reason``,
and the harness reports it as not available instead of running it.

Seeds: ``policies/<gait>.pt`` is the first training seed of a gait; a second (third, ...)
seed is ``policies/<gait>_seed2.pt`` (``_seed3``, ...), likewise ``eg.pt`` / ``eg_seed2.pt``.
``policy_seeds`` lists the files of one name; each is evaluated and both are reported with
their spread.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from multigait_control.core.observation import PROPRIO_DIM, ObservationConfig
from multigait_control.core.policy_file import (
    PolicyConfig,
    load_policy,
    trained_joint_dynamics,
    trained_target_margin,
)
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS
from multigait_sim.pd import PDConfig

#: Forward-command sweeps (m/s) of the multigait columns: Table 5's span.
MULTIGAIT_SWEEP = (0.0, 3.0)
SINGLE_SWEEPS = {"walk": (0.0, 1.0), "trot": (0.0, 2.5), "gallop": (0.0, 3.0)}


def policy_seeds(policy_dir: Path, name: str) -> list[Path]:
    """``<name>.pt`` then ``<name>_seed<k>.pt`` in k order: the files of one policy's seeds."""
    files = [policy_dir / f"{name}.pt"] if (policy_dir / f"{name}.pt").exists() else []
    extra = []
    for p in policy_dir.glob(f"{name}_seed*.pt"):
        m = re.fullmatch(rf"{re.escape(name)}_seed(\d+)\.pt", p.name)
        if m:
            extra.append((int(m.group(1)), p))
    return files + [p for _, p in sorted(extra)]


@dataclass
class RunSpec:
    """One batch: ``commands`` (N,) forward commands (m/s) the rollout starts at, ``seed``,
    ``duration`` (s) the longest it will run, ``terrain`` (None: flat ground sized for the run)
    and ``spawn`` (N, 3) x, y, yaw (None: the env's random spot near the origin), ``nthread``."""

    commands: np.ndarray
    seed: int
    duration: float
    terrain: object | None = None
    spawn: np.ndarray | None = None
    nthread: int = 2


@dataclass
class Column:
    """One controller column: ``key`` (walk_0.8, fsm, selector, eg, mpc), ``label`` for tables,
    ``sweep`` (low, high) m/s, ``build(spec) -> Rollout``, ``tasks`` (which of protocol's tests it runs: flat, tsr,
    safety), ``seed_label`` (which policy seed or file), ``available``/``reason``; ``sweep``
    None: no sweep, only the RMSE trials (the convex MPC: Table 7 alone)."""

    key: str
    label: str
    sweep: tuple[float, float] | None
    build: object = None
    tasks: tuple[str, ...] = ("flat", "tsr")
    seed_label: str = ""
    available: bool = True
    reason: str = ""
    meta: dict = field(default_factory=dict)


def flat_size(commands: np.ndarray, duration: float, margin: float = 5.0) -> float:
    """Edge (m) of a flat square a robot spawned near its centre cannot leave in ``duration`` s
    at 1.2 x the fastest command in any heading, with ``margin`` m to spare."""
    return max(60.0, 2.0 * (float(np.max(np.abs(commands))) * 1.2 * duration + margin))


class PolicyRollout:
    """A GaitEnv (flat ground or a course, no randomisation, exact observations) driven by one
    TorchScript policy; each step's noisy command is written into the observation the policy
    sees (the observation was built with the previous step's command)."""

    def __init__(self, policy, gait: str, frequency: float, spec: RunSpec, schedule: bool = True,
                 obs: ObservationConfig | None = None):
        n = len(spec.commands)
        meta = policy.metadata
        obs_cfg = obs or replace(ObservationConfig().noiseless(), frequency_input=policy.frequency_input)
        cfg = EnvConfig(gait=gait, num_envs=n, num_models=1, nthread=spec.nthread, randomize=False, curriculum=False,
                        projectile_rate=0.0, episode_length_s=spec.duration + 2.0, zero_command_prob=0.0,
                        seed=spec.seed, init_noise=0.0, joint=trained_joint_dynamics(meta),
                        pd=PDConfig(target_margin=trained_target_margin(meta)), obs=obs_cfg,
                        flat_size=flat_size(spec.commands, spec.duration))
        self.env = env = GaitEnv(cfg, terrain=spec.terrain)
        env.fixed_command = np.stack([spec.commands, np.zeros(n), np.zeros(n)], axis=1)
        env.fixed_frequency = np.full(n, frequency)
        env.spawn_pose = spec.spawn
        env.reset_idx(np.arange(n), first=True)
        self.obs = env.get_observations()
        self.module = policy.module
        self.n, self.control_dt = n, cfg.control_dt
        self.scale = np.array([obs_cfg.lin_vel_scale, obs_cfg.lin_vel_scale, obs_cfg.yaw_rate_scale])
        self.schedule = schedule
        self.gait_index = GAIT_NAMES.index(gait) if gait in GAIT_NAMES else -1

    def step(self, command: np.ndarray) -> dict:
        env = self.env
        cmd = np.zeros((self.n, 3))
        cmd[:, 0] = command
        env.command[:] = cmd
        x = torch.cat([self.obs["policy"], self.obs["history"]], dim=1)
        x[:, PROPRIO_DIM:PROPRIO_DIM + 3] = torch.as_tensor(cmd * self.scale, dtype=torch.float32)
        with torch.inference_mode():
            actions = self.module(x)
        self.obs, _, _, extras = env.step(actions)
        ev = extras["eval"]
        return {"lin_vel_b": ev["lin_vel_b"], "fell": ev["fell"], "contact": ev["contact"],
                "swing": ev["swing"] if self.schedule else None, "power_abs": ev["power_terms"]["abs"],
                "power_net": ev["power_terms"]["net_abs"], "mass": ev["mass"], "joint_vel": ev["joint_vel"],
                "pos": env.state[:, 1:4].copy(), "gait": np.full(self.n, self.gait_index)}

    def kick(self, ids: np.ndarray, dv: np.ndarray) -> None:
        vadr = 1 + self.env.nq
        self.env.state[ids, vadr:vadr + 2] += dv


def single_gait_columns(policy_dir: Path, gaits: tuple[str, ...] = GAIT_NAMES) -> list[Column]:
    """Every gait at its two Table 6 frequencies, for every seed file found (policy_seeds)."""
    cols = []
    for gait in gaits:
        files = policy_seeds(policy_dir, gait)
        for freq in GAITS[gait].eval_frequencies:
            key = f"{gait}_{freq}"
            if not files:
                cols.append(Column(key, f"{gait.capitalize()} {freq} Hz", SINGLE_SWEEPS[gait], available=False,
                                   reason=f"no {policy_dir / (gait + '.pt')}"))
            for k, path in enumerate(files):
                def build(spec, path=path, gait=gait, freq=freq):
                    return PolicyRollout(load_policy(path, gait=gait), gait, freq, spec)
                cols.append(Column(key, f"{gait.capitalize()} {freq} Hz", SINGLE_SWEEPS[gait], build,
                                   seed_label=f"seed{k + 1}:{path.name}", meta={"policy": str(path)}))
    return cols


def eg_columns(policy_dir: Path) -> list[Column]:
    """The EG baseline (Fu et al. 2021): policies/eg.pt (and its seeds, training.train eg), one
    policy with no gait phase input (core.observation's ``phase_input`` off), so no schedule and
    no contact-state error; the env it trained in (its metadata) picks the env's unused clock."""
    files = policy_seeds(policy_dir, "eg")
    if not files:
        return [Column("eg", "EG", MULTIGAIT_SWEEP, available=False,
                       reason=f"no {policy_dir / 'eg.pt'} (the EG policy is not trained yet)")]
    cols = []
    eg_config = PolicyConfig(obs=replace(ObservationConfig(), phase_input=False))
    for k, path in enumerate(files):
        def build(spec, path=path):
            policy = load_policy(path, eg_config)
            gait = policy.metadata.get("training", {}).get("env_config", {}).get("gait", "trot")
            obs = replace(ObservationConfig().noiseless(), phase_input=False, frequency_input=policy.frequency_input)
            return PolicyRollout(policy, gait, GAITS[gait].frequency, spec, schedule=False, obs=obs)
        cols.append(Column("eg", "EG", MULTIGAIT_SWEEP, build, seed_label=f"seed{k + 1}:{path.name}",
                           meta={"policy": str(path)}))
    return cols
