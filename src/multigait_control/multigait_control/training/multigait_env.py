"""Batched multi-gait environment: the frozen walk, trot and gallop policies under per-env gait commands.

``MultiGaitEnv`` is a ``GaitEnv`` (same physics, domain randomisation, terrain curriculum,
observation and logs) in which every environment runs the gait named by its own gait
command, as the policy node does on /gait_command:

* a gait command is the paper's [w, theta] (eq. 1): one-hot (or convex) weights w (3,) over
  GAIT_NAMES and theta (12,) = [phase offsets (4, rad), duty cycles (4, swing share),
  periods (4, s)], one per env;
* the frozen policies are loaded from their TorchScript files (core.policy_file) and run by
  ``GaitPolicyBank``: one batched forward per gait over the envs whose blend includes it,
  the actions blended per eq. 5 with PolicyConfig.switch_blend_s's cross-fade after a change
  of w (``CrossFade``: the policy runner's rule, PolicyRunner.blend_weights, per env),
  and clipped to the smallest target margin of the gaits in the blend, as the runner does;
* the phase is core.phase's integrating generator: a new theta changes the clock's rate and
  slews offsets and duties, so a switch never jumps the phase.

API (N = num_envs; arrays are numpy unless said otherwise):

    bank = GaitPolicyBank.from_dir("policies")                 # walk.pt, trot.pt, gallop.pt
    env = MultiGaitEnv(multigait_env_config(bank, num_envs=64, curriculum=False), bank)
    env.set_gait_command(env_ids, weights (K, 3), theta (K, 12))   # from outside (FSM, selector)
    env.set_command(env_ids, command (K, 3))                   # [v_x, v_y, omega_z] m/s, m/s, rad/s
    obs, reward, dones, extras = env.step_policies()           # one 20 ms control step
    extras["eval"]: per-env readings of that step: "lin_vel_b" (N, 3) m/s, "fell" (N,) bool,
        "joint_vel" (N, 12) rad/s and "torque" (N, 12) N m at the last physics substep,
        "sub_joint_vel" / "sub_torque" (N, S, 12) over the step's S substeps (for
        core.metrics.joint_power and CoT), "max_joint_vel" (N,) rad/s (max |q_dot| over joints
        and substeps: eq. 23's reading), "power" (N,) W (summed |q_dot tau|, substep mean),
        "mass" (N,) kg, "weights" (N, 3) the blend in force, "contact", "swing", "action", ...
    env.gait_weights (N, 3) commanded, env.blend_weights (N, 3) in force, env.theta (N, 12).

A reset (fall, time-out) keeps the env's gait command, restarts its phase clock at random,
and snaps its blend to the commanded weights (no cross-fade into a fresh episode); commands
are redrawn by GaitEnv unless ``fixed_command`` (N, 3), kept across resets, or ``command_source`` (a
callable ``f(env)`` run before every observation, where a command profile sets
``env.command``) supplies them. ``reward`` is GaitEnv's single-gait reward; a selector
computes its own from ``extras["eval"]``.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import torch

from multigait_control.core.policy_file import (
    LoadedPolicy,
    PolicyConfig,
    load_policy_dir,
    trained_joint_dynamics,
    trained_target_margin,
)
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS
from multigait_sim.pd import action_to_target


def file_sha256(path: Path | str) -> str:
    """Hex sha256 of a file's bytes (a gait policy file a selector was trained over)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class GaitPolicyBank:
    """The frozen gait policies, batched over environments (stateless: one bank serves any env).

    ``act(obs, freq, weights)``: obs (N, obs_dim) float32 tensor (the single-gait actor
    observation, core.observation, without the frequency), freq (N,) Hz, the weights in use
    (N, 3) -> the blended actions (N, 12) of eq. 5 (unclipped). ``blend_ticks``: the runner's
    cross-fade (``config.switch_blend_s``) in control steps, which CrossFade applies.
    """

    def __init__(self, policies: dict[str, LoadedPolicy], config: PolicyConfig = PolicyConfig()):
        missing = [g for g in GAIT_NAMES if g not in policies]
        if missing:
            raise ValueError(f"GaitPolicyBank needs every gait's policy; missing {missing}")
        self.policies = policies
        self.config = config
        self.margins = np.array([trained_target_margin(policies[g].metadata) for g in GAIT_NAMES])
        self.freq_at = dataclasses.replace(config.obs, frequency_input=False).policy_dim
        self.blend_ticks = int(round(config.switch_blend_s / config.control_dt))
        self.hashes = {g: file_sha256(p.path) for g, p in policies.items()}

    @classmethod
    def from_dir(cls, policy_dir: Path | str, config: PolicyConfig = PolicyConfig()) -> GaitPolicyBank:
        return cls(load_policy_dir(policy_dir, config), config)

    def joint_dynamics(self):
        """The joint dynamics the policies were trained on (one for all; ValueError if they differ)."""
        dyn = {trained_joint_dynamics(p.metadata) for p in self.policies.values()}
        if len(dyn) != 1:
            raise ValueError(f"the gait policies were trained on different joint dynamics: {dyn}")
        return dyn.pop()

    def physics_dt(self) -> float:
        dts = {float(p.metadata.get("physics_dt", 0.005)) for p in self.policies.values()}
        if len(dts) != 1:
            raise ValueError(f"the gait policies were trained at different physics steps: {dts}")
        return dts.pop()

    def margin(self, weights: np.ndarray) -> np.ndarray:
        """Per env (N, 1) the smallest target margin (rad) of the gaits in the blend."""
        return np.where(weights > 0, self.margins, np.inf).min(axis=1, keepdims=True)

    def act(self, obs: torch.Tensor, freq: np.ndarray, weights: np.ndarray) -> np.ndarray:
        actions = np.zeros((obs.shape[0], robot.NUM_JOINTS))
        k = self.freq_at
        with torch.inference_mode():
            for i, g in enumerate(GAIT_NAMES):
                ids = np.flatnonzero(weights[:, i] > 0)
                if len(ids) == 0:
                    continue
                pol = self.policies[g]
                x = obs[torch.as_tensor(ids)]
                if pol.frequency_input:
                    f = torch.as_tensor(freq[ids], dtype=torch.float32)[:, None]
                    x = torch.cat([x[:, :k], f, x[:, k:]], dim=1)
                actions[ids] += weights[ids, i:i + 1] * pol.module(x).numpy().astype(float)
        return actions


class CrossFade:
    """Per env, the gait weights to run for the commanded ones: after a change a linear fade
    from the weights in use over ``ticks`` control steps (PolicyRunner.blend_weights's rule;
    0: at once)."""

    def __init__(self, num_envs: int, ticks: int, weights: np.ndarray):
        self.ticks = int(ticks)
        self.use = np.array(weights, float)
        self.start, self.to = self.use.copy(), self.use.copy()
        self.k = np.full(num_envs, self.ticks + 1)

    def reset(self, env_ids, weights: np.ndarray) -> None:
        """Snap ``env_ids`` to ``weights`` (len(env_ids), 3): no fade."""
        self.use[env_ids] = self.start[env_ids] = self.to[env_ids] = weights
        self.k[env_ids] = self.ticks + 1

    def blend(self, commanded: np.ndarray) -> np.ndarray:
        """The weights (N, 3) to run this tick for the ``commanded`` (N, 3) ones."""
        commanded = np.asarray(commanded, float)
        n = self.ticks
        if n == 0:
            self.use[:] = self.to[:] = commanded
            return self.use.copy()
        changed = np.any(commanded != self.to, axis=1)
        self.start[changed] = self.use[changed]
        self.to[changed] = commanded[changed]
        self.k[changed] = 0
        fading = self.k <= n
        self.k[fading] += 1
        frac = (self.k[fading] / (n + 1))[:, None]
        self.use[fading] = self.start[fading] + frac * (self.to[fading] - self.start[fading])
        return self.use.copy()


def multigait_env_config(bank: GaitPolicyBank, **overrides) -> EnvConfig:
    """An EnvConfig for the bank's policies: their joint dynamics and physics step, the
    observation without the frequency (the bank inserts it), every gait's frequency range,
    and ``overrides`` (EnvConfig fields). ``gait`` names the Table 3 terrain column only."""
    base = dict(gait="trot", physics_dt=bank.physics_dt(), joint=bank.joint_dynamics(),
                obs=dataclasses.replace(bank.config.obs, frequency_input=False),
                freq_range=(min(GAITS[g].eval_frequencies[0] for g in GAIT_NAMES),
                            max(GAITS[g].eval_frequencies[1] for g in GAIT_NAMES)),
                episode_length_s=20.0, body_contact_calves=True)
    base.update(overrides)
    return EnvConfig(**base)


class MultiGaitEnv(GaitEnv):
    """GaitEnv whose envs each run their own gait command over a GaitPolicyBank (module docstring)."""

    def __init__(self, cfg: EnvConfig, bank: GaitPolicyBank, initial_gait: str = "trot", **kwargs):
        self.bank = bank
        n = cfg.num_envs
        g = GAIT_NAMES.index(initial_gait)
        self.gait_weights = np.zeros((n, 3))
        self.gait_weights[:, g] = 1.0
        self.gait_theta = np.tile(GAITS[initial_gait].theta(), (n, 1))
        self.command_source = None
        super().__init__(cfg, **kwargs)
        self.fade = CrossFade(n, bank.blend_ticks, self.gait_weights)
        self.blend_weights = self.gait_weights.copy()

    # ------------------------------------------------------------- commands
    def set_gait_command(self, env_ids, weights: np.ndarray, theta: np.ndarray) -> None:
        """Gait command [w, theta] for ``env_ids``: weights (K, 3) convex over GAIT_NAMES,
        theta (K, 12) (offsets rad, duties, periods s). Takes effect at the next step: the
        blend fades to w, the phase integrates towards theta."""
        env_ids = np.asarray(env_ids)
        w = np.broadcast_to(np.asarray(weights, float), (len(env_ids), 3))
        th = np.broadcast_to(np.asarray(theta, float), (len(env_ids), 12))
        if np.any(w < 0) or not np.allclose(w.sum(axis=1), 1.0):
            raise ValueError("gait weights must be non-negative and sum to 1")
        if np.any(th[:, 8:12] <= 0) or np.any((th[:, 4:8] <= 0) | (th[:, 4:8] >= 1)):
            raise ValueError("theta needs positive periods and duties strictly between 0 and 1")
        self.gait_weights[env_ids] = w
        self.gait_theta[env_ids] = th
        self.theta[env_ids] = th

    def set_command(self, env_ids, command: np.ndarray) -> None:
        """Velocity command (K, 3) [v_x, v_y, omega_z] (m/s, m/s, rad/s) for ``env_ids``,
        until the next reset redraws it (use ``command_source`` to supply it every step)."""
        self.command[np.asarray(env_ids)] = command

    # ---------------------------------------------------------------- hooks
    def reset_idx(self, env_ids: np.ndarray, first: bool = False) -> None:
        """GaitEnv's reset, then each env's own gait command instead of the single gait's theta."""
        if self.fixed_command is not None and self.fixed_frequency is None:
            self.fixed_frequency = 1.0 / self.gait_theta[:, 8]  # GaitEnv reads it; the gait command decides
        super().reset_idx(env_ids, first)
        self.theta[env_ids] = self.gait_theta[env_ids]
        self.phase.reset(env_ids, self.theta[env_ids], clock=self.phase.clock[env_ids])
        if not first:
            self.fade.reset(env_ids, self.gait_weights[env_ids])

    def _resample_commands(self) -> None:
        if self.command_source is not None:
            self.command_source(self)
        else:
            super()._resample_commands()

    def _actions_to_targets(self, actions: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        return action_to_target(actions.detach().cpu().numpy(), self.cfg.pd, self.bank.margin(self.blend_weights))

    def _log_and_reset(self, m, terms, fell, time_out, diverged, a) -> dict:
        weights = self.blend_weights.copy()
        extras = super()._log_and_reset(m, terms, fell, time_out, diverged, a)
        ev = extras["eval"]
        ev["torque"] = m["torque"]
        ev["sub_joint_vel"], ev["sub_torque"] = m["sub_qvel"], m["torque_sub"]
        ev["max_joint_vel"] = np.abs(m["sub_qvel"]).max(axis=(1, 2))
        ev["weights"] = weights
        return extras

    # ----------------------------------------------------------------- step
    def step_policies(self):
        """One 20 ms control step: every env's policies on its observation, blended, then GaitEnv.step."""
        obs = self.get_observations()
        x = torch.cat([obs["policy"], obs["history"]], dim=1)
        self.blend_weights = self.fade.blend(self.gait_weights)
        actions = self.bank.act(x, 1.0 / self.theta[:, 8], self.blend_weights)
        return self.step(torch.as_tensor(actions, dtype=torch.float32))
