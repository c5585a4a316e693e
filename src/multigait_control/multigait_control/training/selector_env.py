"""The gait selector's RL environment (rsl_rl VecEnv) over MultiGaitEnv's frozen gait policies.

One selector step is ``decimation`` (10) control steps, 5 Hz. Observation: eq. 1's, built by
core.selector_observation.selector_observation (the node's own function): the height map on
the /height_map grid (multigait_sim.terrain.height_map), the noisy velocity command the
policies get, the proprioceptive history (the gait observation's, newest first, with the
training noise) and the previous decision. Action (N, 2): [gait index (0, 1, 2 as a float),
u], u in [-1, 1] (clipped) mapped to the gait's frequency range
(core.selector_observation.frequency_of); offsets and duty stay at Table 4's. Rewards:
training.selector_rewards (eqs. 20 to 24), each term logged as /selector_reward/<term>.

Commands: each env's forward speed follows segments of ``segment_s`` seconds, each a hold
(the speed stays), a ramp (linear to a new speed drawn over ``vx_range``) or a step (jump to
it), with a yaw rate drawn per segment; the forward speed is then slewed at ``command_accel``
(core.commands.slew, as the stack's nodes pass it on: a step becomes a ramp), and
``command_noise`` m/s of Gaussian noise is added to v_x at every control step (section 4.2.2's).
The tracking error is measured against the slewed noiseless command. Terrain: the gait
policies' curriculum (Table 3, GaitEnv) unless ``curriculum`` is off.

Decisions: the sampled action passes through ``decisions`` (core.selection.hold_decisions, the
filter the stack holds the trained selector's decisions by; no margin, as the action is
sampled): with a dwell, a gait that has not run its dwell stays, at the action's u mapped into
its own range and smoothed. The held decision is what the env runs, rewards and observes as
the previous action. Default: no filter.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDict

from multigait_control.core.commands import CommandLimits, slew
from multigait_control.core.observation import vector_in_body
from multigait_control.core.paths import policy_dir as default_policy_dir
from multigait_control.core.selection import DecisionFilterConfig, fsm_select, hold_decisions
from multigait_control.core.selector_observation import SelectorObsConfig, frequency_of, selector_observation
from multigait_control.training import selector_rewards as SR
from multigait_control.training.multigait_env import GaitPolicyBank, MultiGaitEnv, multigait_env_config
from multigait_msgs_py.gait_table import FSM_TABLE, GAIT_NAMES, GAITS
from multigait_sim import terrain as T

_THETA = np.stack([GAITS[g].theta() for g in GAIT_NAMES])  # Table 4, nominal periods
_WALK_TOP = FSM_TABLE[0].high  # m/s: the top of Table 5's walk band
_WALK = GAIT_NAMES.index("walk")


@dataclass(frozen=True)
class SelectorEnvConfig:
    """Selector training environment settings.

    Attributes:
        num_envs: parallel robots.
        nthread: MuJoCo rollout threads.
        decimation: control steps (20 ms) per selector step: 10, 5 Hz.
        episode_length_s: episode length (s).
        vx_range: forward speed command range (m/s).
        yaw_range: yaw-rate command range (rad/s), drawn per segment.
        command_noise: std (m/s) of the noise on v_x at every control step.
        command_accel: m/s^2, the forward command's slew (0: raw steps; the stack's nodes
            slew at core.commands.CommandLimits().accel).
        segment_s: duration range (s) of one command segment.
        segment_probs: probabilities of a hold, a ramp and a step.
        curriculum: the Table 3 terrain curriculum (False: flat ground).
        randomize: Table 2's domain randomisation.
        projectile_rate: pushes per second per robot (GaitEnv's).
        policy_dir: the gait policies' folder ("" : the repository's policies/).
        seed: RNG seed.
        obs: the selector's observation.
        reward: eqs. 20-24's weights.
        decisions: the decision filter the sampled actions pass through (its period_s must
            be the selector step, decimation x 20 ms; module docstring).
    """

    num_envs: int = 128
    nthread: int = 2
    decimation: int = 10
    episode_length_s: float = 20.0
    vx_range: tuple[float, float] = (0.0, 3.0)
    yaw_range: tuple[float, float] = (-0.3, 0.3)
    command_noise: float = 0.1
    command_accel: float = CommandLimits().accel
    segment_s: tuple[float, float] = (2.0, 6.0)
    segment_probs: tuple[float, float, float] = (0.3, 0.4, 0.3)
    curriculum: bool = True
    randomize: bool = True
    projectile_rate: float = 0.1
    policy_dir: str = ""
    seed: int = 1
    obs: SelectorObsConfig = field(default_factory=SelectorObsConfig)
    reward: SR.SelectorRewardConfig = field(default_factory=SR.SelectorRewardConfig)
    decisions: DecisionFilterConfig = field(default_factory=DecisionFilterConfig)


class CommandProfile:
    """Per-env piecewise forward-speed commands (hold / ramp / step segments, SelectorEnvConfig)."""

    def __init__(self, n: int, cfg: SelectorEnvConfig, rng: np.random.Generator):
        self.cfg, self.rng = cfg, rng
        self.t = np.zeros(n)  # s since the segment began
        self.dur = np.ones(n)
        self.v0 = np.zeros(n)
        self.v1 = np.zeros(n)
        self.ramp = np.zeros(n, bool)
        self.yaw = np.zeros(n)
        self.reset(np.arange(n))

    def reset(self, ids: np.ndarray) -> None:
        """A fresh episode: start held at a speed drawn over vx_range."""
        v = self.rng.uniform(*self.cfg.vx_range, len(ids))
        self.v0[ids] = self.v1[ids] = v
        self._new_segment(ids, hold=True)

    def _new_segment(self, ids: np.ndarray, hold: bool = False) -> None:
        cfg, k = self.cfg, len(ids)
        self.v0[ids] = self.value()[ids]
        kind = np.zeros(k, int) if hold else self.rng.choice(3, k, p=cfg.segment_probs)
        target = self.rng.uniform(*cfg.vx_range, k)
        self.v1[ids] = np.where(kind == 0, self.v0[ids], target)
        self.v0[ids] = np.where(kind == 2, target, self.v0[ids])
        self.ramp[ids] = kind == 1
        self.dur[ids] = self.rng.uniform(*cfg.segment_s, k)
        self.t[ids] = 0.0
        self.yaw[ids] = self.rng.uniform(*cfg.yaw_range, k)

    def value(self) -> np.ndarray:
        """The noiseless forward command (N,) m/s."""
        frac = np.where(self.ramp, np.clip(self.t / self.dur, 0.0, 1.0), 1.0)
        return self.v0 + frac * (self.v1 - self.v0)

    def advance(self, dt: float) -> None:
        self.t += dt
        done = np.flatnonzero(self.t >= self.dur)
        if len(done):
            self._new_segment(done)


class SelectorEnv:
    """rsl_rl VecEnv: the gait selector over a MultiGaitEnv (module docstring)."""

    def __init__(self, cfg: SelectorEnvConfig, bank: GaitPolicyBank | None = None, device: str = "cpu"):
        self.cfg, self.device = cfg, device
        self.bank = bank or GaitPolicyBank.from_dir(cfg.policy_dir or default_policy_dir())
        self.num_envs = n = cfg.num_envs
        self.num_actions = 2
        self.rng = np.random.default_rng(cfg.seed + 1000)
        env_cfg = multigait_env_config(self.bank, num_envs=n, nthread=cfg.nthread, seed=cfg.seed,
                                       episode_length_s=cfg.episode_length_s, curriculum=cfg.curriculum,
                                       randomize=cfg.randomize, projectile_rate=cfg.projectile_rate,
                                       vx_range=cfg.vx_range, obs=self.bank.config.obs)
        self.env = MultiGaitEnv(env_cfg, self.bank)
        self.max_episode_length = int(round(cfg.episode_length_s / (cfg.decimation * env_cfg.control_dt)))
        if abs(cfg.decisions.period_s - cfg.decimation * env_cfg.control_dt) > 1e-9:
            raise ValueError(f"decisions.period_s {cfg.decisions.period_s} s is not the selector step "
                             f"{cfg.decimation * env_cfg.control_dt} s")
        self.held = np.zeros(n, int)  # decisions the held gait has run
        self.fresh = np.ones(n, bool)  # no decision of the selector yet this episode
        self.profile = CommandProfile(n, cfg, self.rng)
        self.base_command = np.zeros((n, 3))
        self.vx = self.profile.value().copy()  # the slewed noiseless forward command (m/s)
        self.gait = np.zeros(n, int)
        self.frequency = np.zeros(n)
        self.env.command_source = self._command_source
        self._start_decisions(np.arange(n))
        self.env.reset_idx(np.arange(n))
        # spread the episodes' ends so that time-outs do not come in waves
        self.env.episode_length_buf = torch.randint(1, self.env.max_episode_length, (n,))
        self._apply_command(np.arange(n))
        self.env._obs = self.env._compute_obs(np.zeros((n, 12)), np.zeros((n, 4)), np.zeros(n))
        self.episode_length_buf = self.env.episode_length_buf // cfg.decimation
        self._obs = self._observe()

    # ------------------------------------------------------------ commands
    def _apply_command(self, ids: np.ndarray) -> None:
        vx = self.vx[ids]
        self.base_command[ids] = np.c_[vx, np.zeros(len(ids)), self.profile.yaw[ids]]
        noisy = self.base_command[ids].copy()
        noisy[:, 0] += self.rng.normal(0.0, self.cfg.command_noise, len(ids))
        self.env.command[ids] = noisy

    def _command_source(self, env: MultiGaitEnv) -> None:
        """Run by MultiGaitEnv before each observation: advance the profile, restart the
        profile and the decision of the envs that just reset, set the noisy command."""
        self.profile.advance(env.cfg.control_dt)
        self.vx = slew(self.vx, self.profile.value(), self.cfg.command_accel, env.cfg.control_dt)
        fresh = np.flatnonzero(env.episode_length_buf.numpy() == 0)
        if len(fresh):
            self.profile.reset(fresh)
            self.vx[fresh] = self.profile.value()[fresh]  # an episode starts held at its speed
            self._start_decisions(fresh)
        self._apply_command(np.arange(self.num_envs))

    def _start_decisions(self, ids: np.ndarray) -> None:
        """A fresh episode starts in Table 5's gait for its command (the selector decides at its next step)."""
        for i in ids:
            c = fsm_select(self.vx[i])
            self.gait[i], self.frequency[i] = GAIT_NAMES.index(c.active_gait), c.frequency
        self.fresh[ids] = True  # the selector's first decision is free, as the node's is
        self._set_gaits(ids)

    def _set_gaits(self, ids: np.ndarray) -> None:
        th = _THETA[self.gait[ids]].copy()
        th[:, 8:12] = (1.0 / self.frequency[ids])[:, None]
        self.env.set_gait_command(ids, np.eye(3)[self.gait[ids]], th)

    # --------------------------------------------------------- observation
    def _observe(self) -> TensorDict:
        env = self.env
        qpos = env.state[:, 1:1 + env.nq]
        qvel = env.state[:, 1 + env.nq:1 + env.nq + env.nv]
        yaw = 2.0 * np.arctan2(qpos[:, 6], qpos[:, 3])
        hm = T.height_map(env.terrain, qpos[:, 0:3], yaw)
        obs = selector_observation(hm, env.command, env.obs_builder.history[:, :self.cfg.obs.history_length],
                                   self.gait, self.frequency, self.cfg.obs)
        priv = np.concatenate([obs, vector_in_body(qpos[:, 3:7], qvel[:, 0:3]), self.base_command,
                               env.level[:, None] / max(env.cfg.terrain_levels - 1, 1)], axis=1)
        f = lambda a: torch.as_tensor(a, dtype=torch.float32)  # noqa: E731
        return TensorDict({"policy": f(obs), "critic": f(priv)}, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._obs

    # ---------------------------------------------------------------- step
    def decode(self, actions: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """Actions (N, 2) -> gait index (N,) and frequency (N,) Hz."""
        a = actions.detach().cpu().numpy()
        gait = np.clip(np.rint(a[:, 0]), 0, len(GAIT_NAMES) - 1).astype(int)
        return gait, frequency_of(gait, a[:, 1])

    def hold(self, actions: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """The decision the env runs for actions (N, 2): decode's, through ``cfg.decisions``;
        updates how long each env's gait has been held."""
        want_g, want_f = self.decode(actions)
        u = actions[:, 1].detach().cpu().numpy()  # frequency_of clips it
        gait, freq, self.held = hold_decisions(want_g, want_f, frequency_of(self.gait, u),
                                               np.where(self.fresh, -1, self.gait), self.frequency, self.held,
                                               self.cfg.decisions)
        self.fresh[:] = False
        return gait, freq

    def step(self, actions: torch.Tensor):
        cfg, env, n = self.cfg, self.env, self.num_envs
        prev_w, prev_f = np.eye(3)[self.gait], self.frequency.copy()
        self.gait, self.frequency = self.hold(actions)
        all_ids = np.arange(n)
        self._set_gaits(all_ids)
        w_now, f_now = np.eye(3)[self.gait], self.frequency.copy()
        sq_err, power, speed, vmax = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        falls, time_out, mass = np.zeros(n), np.zeros(n, bool), np.zeros(n)
        for _ in range(cfg.decimation):
            target = self.base_command.copy()  # the command this control step runs under, noiseless
            _, _, dones, extras = env.step_policies()
            ev = extras["eval"]
            v = ev["lin_vel_b"]
            sq_err += (target[:, 0] - v[:, 0]) ** 2 + (target[:, 1] - v[:, 1]) ** 2
            power += ev["power"]
            speed += np.linalg.norm(v[:, :2], axis=1)
            vmax = np.maximum(vmax, ev["max_joint_vel"])
            mass = ev["mass"]
            falls += ev["fell"]
            time_out |= extras["time_outs"].numpy()
        k = cfg.decimation
        m = {"speed_error": np.sqrt(sq_err / k), "falls": falls, "weights": w_now, "frequency": f_now,
             "prev_weights": prev_w, "prev_frequency": prev_f, "max_joint_speed": vmax,
             "power": power / k, "mass": mass, "speed": speed / k}
        terms = SR.reward_terms(m, cfg.reward)
        reward = sum(terms.values())
        done = (falls > 0) | time_out
        self.episode_length_buf = env.episode_length_buf // k
        self._obs = self._observe()
        log = {f"/selector_reward/{t}": float(np.mean(v)) for t, v in terms.items()}
        log.update({f"/selector/share_{g}": float(np.mean(self.gait == i)) for i, g in enumerate(GAIT_NAMES)})
        log.update({"/selector/frequency": float(np.mean(f_now)), "/selector/fall_rate": float(np.mean(falls > 0)),
                    "/selector/switch_rate": float(np.mean(np.any(w_now != prev_w, axis=1))),
                    "/selector/speed_error": float(np.mean(m["speed_error"])),
                    "/selector/cot": float(np.mean(-SR.cot(m["power"], mass, m["speed"]))),
                    "/selector/max_joint_vel": float(np.mean(vmax)),
                    "/selector/command": float(np.mean(self.base_command[:, 0])),
                    "/curriculum/level": float(np.mean(env.level))})
        low = target[:, 0] < _WALK_TOP
        if low.any():  # the walk's share where Table 5 walks: logged on the steps that have such commands
            log["/selector/walk_share_in_walk_band"] = float(np.mean(self.gait[low] == _WALK))
        extras = {"time_outs": torch.as_tensor(time_out & (falls == 0)), "log": log,
                  "selector": {"gait": self.gait.copy(), "frequency": f_now, **m}}
        return self._obs, torch.as_tensor(reward, dtype=torch.float32), torch.as_tensor(done), extras

    # ------------------------------------------------------------ curricula
    def curriculum_state(self) -> dict:
        return self.env.curriculum_state()

    def load_curriculum_state(self, state: dict) -> None:
        self.env.load_curriculum_state(state)

    def reset_idx(self, env_ids: np.ndarray, first: bool = False) -> None:
        self.env.reset_idx(env_ids, first)
        self._obs = self._observe()


def config_from_dict(d: dict, seed: int = 1) -> SelectorEnvConfig:
    """A SelectorEnvConfig from the YAML's ``env`` mapping (lists become tuples; ``reward`` and ``obs`` nested)."""
    d = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
    if "reward" in d:
        r = dict(d["reward"])
        base = SR.SelectorRewardConfig()
        r["weights"] = {**base.weights, **r.get("weights", {})}
        d["reward"] = SR.SelectorRewardConfig(**r)
    if "obs" in d:
        d["obs"] = SelectorObsConfig(**d["obs"])
    if "decisions" in d:
        d["decisions"] = DecisionFilterConfig(**d["decisions"])
    unknown = set(d) - {f.name for f in dataclasses.fields(SelectorEnvConfig)}
    if unknown:
        raise ValueError(f"unknown selector env settings {sorted(unknown)}")
    return SelectorEnvConfig(seed=seed, **d)
