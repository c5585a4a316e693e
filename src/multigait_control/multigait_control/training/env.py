"""Batched MuJoCo training environment for one gait (rsl_rl VecEnv).

N robots, each in its own MjData, are stepped together by one
``mujoco.rollout.Rollout`` call per control step, on a thread pool (MuJoCo's own
threads, no Python loop per environment). The PD law, latency, phase generator and
observation builder are the runtime's own (multigait_sim.pd, multigait_control.core.phase,
multigait_control.core.observation), so the trained policy sees what the policy node sees.

Physics step: ``physics_dt`` (default 5 ms, 4 substeps per 20 ms control period)
for speed; the sim node runs the same model at 1 ms and the sim-to-sim check
measures the difference. Latency is quantised to the physics step.

Domain randomisation (Table 2) is drawn per environment at every reset into that
environment's own MjModel copy (``num_models`` 0, the default), so no robot's dynamics
change mid-episode; a smaller shared pool (``num_models`` > 0) trades that for memory
(each copy carries the terrain height field, about 2 MB).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import mujoco
import mujoco.rollout
import numpy as np
import torch
from tensordict import TensorDict

from multigait_control.core import metrics
from multigait_control.core import phase as phase_mod
from multigait_control.core.observation import (
    ObservationBuilder,
    ObservationConfig,
    gravity_in_body,
    proprio_state,
    scale_command,
    vector_in_body,
)
from multigait_control.training import rewards as R
from multigait_control.training import sampling as S
from multigait_control.training import terminations as TM
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAITS, THETA_PERIOD, THETA_PERIODS
from multigait_sim import terrain as T
from multigait_sim.dynamics import JointDynamics, apply_joint_dynamics
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.pd import PDConfig, action_to_target, apply_pd_gains, delayed_targets, substeps


@dataclass(frozen=True)
class EnvConfig:
    """Training environment settings (units in each field's comment).

    Attributes:
        gait: gait name (walk, trot, gallop); phase offsets and duty from Table 4.
        num_envs: number of parallel robots.
        num_models: 0 gives every environment its own randomised MjModel; N > 0 shares a
            pool of N models, re-drawn when an environment using one resets.
        nthread: MuJoCo rollout threads.
        physics_dt: physics timestep (s).
        control_dt: policy period (s), 50 Hz.
        episode_length_s: episode length (s), 8 s as in Table 1.
        vx_range: forward speed command range (m/s).
        yaw_range: yaw-rate command range (rad/s).
        zero_command_prob: share of episodes commanded to stand still.
        command_resample_s: draw a new command (same range, same standing share) every this
            many seconds of an episode (0: one command per episode, as the committed
            policies were trained; the live stack changes commands mid-stride).
        frequency_resample: with ``command_resample_s``, also draw a new gait frequency from
            ``freq_range`` at each change (the FSM of Table 5 changes the trot's and the
            gallop's frequency as the speed crosses a band); the phase clock integrates, so
            the phase never jumps.
        command_curriculum: start with forward commands up to vx_range[0] +
            command_curriculum_start (m/s) and raise the top by command_curriculum_step
            whenever the finished episodes' mean speed error is under
            command_curriculum_error (m/s); without it the whole vx_range is sampled.
        command_curriculum_episodes: finished episodes pooled into one curriculum decision
            (256: about one episode length of the 256 envs). 0 is the first recipes' rule (the
            episodes that end in one control step, when at least 8 do: in effect only at resumes).
        freq_range: gait frequency range sampled per episode (Hz).
        freq_low_share: share of those draws put at freq_range's low end exactly, the rest
            uniform (0: all uniform, as every committed policy was trained). The gallop's
            2.0 Hz, the low end, is where a uniform draw leaves it without a feasible range.
        randomize: apply Table 2's domain randomisation.
        payload_range: added trunk mass (kg).
        friction_range: friction coefficient.
        motor_strength_range: torque multiplier.
        pd_factor_range: multiplier on kp and kd.
        latency_range_ms: action latency (ms).
        joint_damping_range: passive joint damping (N m s/rad) drawn per model at reset
            (an option for users modelling a drivetrain; None keeps ``joint.damping``).
        curriculum: use the Table 3 terrain curriculum (else flat ground).
        curriculum_slope_scale: terrain.TerrainParams.slope_scale of its slope tiles (1: Table 3).
        flat_size: edge of the square flat ground used without the curriculum (m); the
            robot spawns within 1 m of its centre, and a robot that walks off the height
            field falls, so evaluations size it for their longest run.
        terrain_levels: curriculum difficulty levels.
        tile_size: curriculum tile edge (m).
        terrain_resolution: height-field cell size (m).
        projectile_rate: projectile hits per second per robot (Table 3: 0.1 kg at 40 m/s).
        projectile_mass: kg.
        projectile_speed: m/s.
        init_noise: joint position noise at reset (rad).
        terminate_on_body_contact: a thigh or the trunk on the ground (robot.FALL_GEOMS, the
            touch zones of robot.FALL_TOUCH_INDEX) ends the episode as a fall. Off in recipes 1
            to 3, whose gallops and walks learned to rest on their knees.
        body_contact_calves: a calf on the ground (robot.CALF_TOUCH_SENSORS) counts as body
            contact too, in the logged metric and, with terminate_on_body_contact, as a fall.
        seed: RNG seed.
    """

    gait: str = "trot"
    num_envs: int = 256
    num_models: int = 0
    nthread: int = 2
    physics_dt: float = 0.005
    control_dt: float = 0.02
    episode_length_s: float = 8.0
    vx_range: tuple[float, float] = (0.0, 1.5)
    yaw_range: tuple[float, float] = (-0.5, 0.5)
    zero_command_prob: float = 0.05
    command_resample_s: float = 0.0
    frequency_resample: bool = False
    command_curriculum: bool = False
    command_curriculum_start: float = 1.0
    command_curriculum_step: float = 0.1
    command_curriculum_error: float = 0.35
    command_curriculum_episodes: int = 256
    freq_range: tuple[float, float] = (1.2, 2.4)
    freq_low_share: float = 0.0
    randomize: bool = True
    payload_range: tuple[float, float] = (-2.0, 4.0)
    friction_range: tuple[float, float] = (0.3, 1.7)
    motor_strength_range: tuple[float, float] = (0.8, 1.2)
    pd_factor_range: tuple[float, float] = (0.9, 1.1)
    latency_range_ms: tuple[float, float] = (0.0, 20.0)
    joint_damping_range: tuple[float, float] | None = None
    curriculum: bool = True
    curriculum_slope_scale: float = 1.0
    flat_size: float = 60.0
    terrain_levels: int = 6
    tile_size: float = 6.0
    terrain_resolution: float = 0.05
    projectile_rate: float = 0.25
    projectile_mass: float = 0.1
    projectile_speed: float = 40.0
    init_noise: float = 0.1
    terminate_on_body_contact: bool = False
    body_contact_calves: bool = False
    seed: int = 1
    obs: ObservationConfig = field(default_factory=ObservationConfig)
    pd: PDConfig = field(default_factory=PDConfig)
    joint: JointDynamics = field(default_factory=JointDynamics)
    reward: R.RewardConfig = field(default_factory=R.RewardConfig)


class GaitEnv:
    """rsl_rl VecEnv over N MuJoCo robots for one gait."""

    def __init__(self, cfg: EnvConfig, device: str = "cpu", terrain: T.Terrain | None = None):
        """``terrain``: a height field to run on instead of the curriculum or the flat ground
        (an evaluation's test course, evaluation.courses); place the robots on it with
        ``spawn_pose``."""
        self.cfg = cfg
        self.device = device
        self.num_envs = n = cfg.num_envs
        self.num_actions = robot.NUM_JOINTS
        self.nsub = substeps(cfg.physics_dt, cfg.control_dt)
        self.max_episode_length = int(round(cfg.episode_length_s / cfg.control_dt))
        self.rng = np.random.default_rng(cfg.seed)
        self.gait = GAITS[cfg.gait]
        self._touch = robot.FALL_TOUCH_SENSORS + (robot.CALF_TOUCH_SENSORS if cfg.body_contact_calves else ())

        spec = load_spec()
        if terrain is not None:
            self.terrain = terrain
        elif cfg.curriculum:
            self.terrain = T.curriculum_terrain(
                cfg.gait, cfg.terrain_levels, cfg.tile_size, cfg.terrain_resolution, seed=cfg.seed,
                slope_scale=cfg.curriculum_slope_scale)
            pad = 4.0
            h = self.terrain.heights
            cells = int(pad / self.terrain.resolution)
            self.terrain = T.Terrain(
                np.pad(h, cells), self.terrain.resolution, (-pad, -pad), self.terrain.tile_size,
                self.terrain.levels, self.terrain.kinds,
            )
            self.tile_origin = np.array([0.0, 0.0])
        else:
            self.terrain = T.flat_terrain(size=cfg.flat_size, resolution=0.5)
        self.terrain.add_to_spec(spec)
        base = spec.compile()
        base.opt.timestep = cfg.physics_dt
        self.ids = RobotIds.from_model(base)
        apply_pd_gains(base, self.ids.actuator, cfg.pd)
        apply_joint_dynamics(base, self.ids.dof_adr, cfg.joint)
        self.base_model = base
        self.num_models = cfg.num_models if cfg.num_models > 0 else n
        self.models = [copy.deepcopy(base) for _ in range(self.num_models)]
        self.nominal_trunk_mass = float(base.body_mass[self.ids.trunk_body])
        self.nominal_trunk_inertia = base.body_inertia[self.ids.trunk_body].copy()
        self.datas = [mujoco.MjData(base) for _ in range(max(cfg.nthread, 1))]
        self.scratch = mujoco.MjData(base)
        self.rollout = mujoco.rollout.Rollout(nthread=cfg.nthread)
        self.state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.nstate = mujoco.mj_stateSize(base, self.state_spec)
        self.nq, self.nv = base.nq, base.nv
        # Columns of a mjSTATE_FULLPHYSICS state row: [time, qpos (nq), qvel (nv), act, ...].
        self.qpos_cols = slice(1, 1 + self.nq)
        self.qvel_cols = slice(1 + self.nq, 1 + self.nq + self.nv)
        self._roll_state = np.zeros((n, self.nsub, self.nstate))
        self._roll_sens = np.zeros((n, self.nsub, base.nsensordata))

        self.vx_max = cfg.vx_range[1]
        if cfg.command_curriculum:
            self.vx_max = min(cfg.vx_range[0] + cfg.command_curriculum_start, cfg.vx_range[1])
        self.vel_err_sum = np.zeros(n)
        self._curriculum_pool = [0.0, 0]  # summed mean speed errors and count of finished episodes
        # Set by an evaluation: per-env commands (N, 3) and gait frequencies (N,) kept across resets.
        self.fixed_command: np.ndarray | None = None
        #: Wall time inside step() and inside the physics call, and env steps taken (benchmarks).
        self.timing = {"step_s": 0.0, "physics_s": 0.0, "steps": 0}
        self.fixed_frequency: np.ndarray | None = None
        #: Set by an evaluation: per-env spawn x, y (m) and yaw (rad), (N, 3), used at every reset
        #: instead of the curriculum's tile or the random spot and heading of the flat ground.
        self.spawn_pose: np.ndarray | None = None

        # Per-env randomisation draws (model pool entries carry friction, mass, gains).
        self.model_of_env = np.arange(n) if cfg.num_models <= 0 else self.rng.integers(0, cfg.num_models, n)
        self.model_params = np.zeros((self.num_models, 4))  # payload, friction, strength, pd
        self.model_damping = np.full(self.num_models, cfg.joint.damping)  # N m s/rad, for the power logs
        self.model_pd_kd = np.full(self.num_models, cfg.pd.kd)  # the PD's kd in force (N m s/rad), likewise
        for k in range(self.num_models):
            self._randomise_model(k)
        self.latency_steps = np.zeros(n, dtype=int)

        # Curriculum state.
        self.level = np.zeros(n, dtype=int)
        self.kind = self.rng.integers(0, max(len(self.terrain.kinds), 1), n)
        self.spawn_xy = np.zeros((n, 2))

        # Runtime state.
        self.state = np.zeros((n, self.nstate))
        self.command = np.zeros((n, 3))
        self.theta = np.tile(self.gait.theta(), (n, 1))
        self.phase = phase_mod.PhaseGenerator(n, self.theta)
        self.obs_builder = ObservationBuilder(n, cfg.obs)
        self.last_action = np.zeros((n, 12))
        self.last_target = np.tile(robot.DEFAULT_JOINT_POS, (n, 1))
        self.last_torque = np.zeros((n, 12))
        self.episode_length_buf = torch.zeros(n, dtype=torch.long)
        self.episode_sums = {k: np.zeros(n) for k in R.TERMS}
        self.vel_filtered = np.zeros((n, 3))  # (v_x, v_y, yaw rate) for reward.velocity_filter_periods
        self.reset_idx(np.arange(n), first=True)
        self._obs = self._compute_obs(np.zeros((n, 12)), np.zeros((n, 4)), np.zeros(n))

    # ----------------------------------------------------------------- resets
    def _randomise_model(self, k: int) -> None:
        cfg, m, ids = self.cfg, self.models[k], self.ids
        if cfg.randomize:
            payload = self.rng.uniform(*cfg.payload_range)
            friction = self.rng.uniform(*cfg.friction_range)
            strength = self.rng.uniform(*cfg.motor_strength_range)
            pdf = self.rng.uniform(*cfg.pd_factor_range)
        else:
            payload, friction, strength, pdf = 0.0, 1.0, 1.0, 1.0
        mass = self.nominal_trunk_mass + payload
        m.body_mass[ids.trunk_body] = mass
        m.body_inertia[ids.trunk_body] = self.nominal_trunk_inertia * mass / self.nominal_trunk_mass
        m.geom_friction[:, 0] = friction
        apply_pd_gains(m, ids.actuator, cfg.pd, motor_strength=strength, pd_factor=pdf)
        self.model_pd_kd[k] = cfg.pd.kd * strength * pdf
        if cfg.randomize and cfg.joint_damping_range is not None:
            self.model_damping[k] = self.rng.uniform(*cfg.joint_damping_range)
            apply_joint_dynamics(m, ids.dof_adr, cfg.joint, damping=self.model_damping[k])
        self.model_params[k] = (payload, friction, strength, pdf)

    def _update_curriculum(self, env_ids: np.ndarray) -> None:
        if not self.cfg.curriculum or len(env_ids) == 0:
            return
        qpos = self.state[env_ids, self.qpos_cols]
        dist = np.linalg.norm(qpos[:, 0:2] - self.spawn_xy[env_ids], axis=1)
        commanded = np.abs(self.command[env_ids, 0]) * self.cfg.episode_length_s
        up = dist > np.minimum(self.cfg.tile_size * 0.5, 0.8 * commanded + 0.5)
        down = (dist < 0.4 * commanded) & ~up
        lvl = self.level[env_ids] + up.astype(int) - down.astype(int)
        top = lvl >= self.cfg.terrain_levels
        lvl[top] = self.rng.integers(0, self.cfg.terrain_levels, top.sum())
        self.level[env_ids] = np.clip(lvl, 0, self.cfg.terrain_levels - 1)

    def curriculum_state(self) -> dict:
        """The curricula's progress (terrain level and tile kind per env, command range top),
        for a checkpoint: a resumed run continues where it was instead of from level 0."""
        return {"level": self.level.tolist(), "kind": self.kind.tolist(), "vx_max": self.vx_max}

    def load_curriculum_state(self, state: dict) -> None:
        """Restore ``curriculum_state()``; a different env count or level count raises ValueError.
        Robots move to their restored tiles at their next reset."""
        level, kind = np.asarray(state["level"], int), np.asarray(state["kind"], int)
        if level.shape != self.level.shape:
            raise ValueError(f"curriculum state for {level.size} envs, this env has {self.level.size}")
        if level.size and (level.max() >= self.cfg.terrain_levels or kind.max() >= max(len(self.terrain.kinds), 1)):
            raise ValueError("curriculum state has levels or terrain kinds this env does not have")
        self.level[:], self.kind[:] = level, kind
        self.vx_max = float(state["vx_max"])

    def reset_idx(self, env_ids: np.ndarray, first: bool = False) -> None:
        cfg, n = self.cfg, len(env_ids)
        if n == 0:
            return
        if not first:
            self._update_curriculum(env_ids)
        if cfg.randomize:
            for k in np.unique(self.model_of_env[env_ids]):
                self._randomise_model(int(k))
            if cfg.num_models > 0:
                self.model_of_env[env_ids] = self.rng.integers(0, cfg.num_models, n)
            lat = self.rng.uniform(*cfg.latency_range_ms, n) / (1000.0 * cfg.physics_dt)
            self.latency_steps[env_ids] = np.round(lat).astype(int)
        if cfg.curriculum:
            self.kind[env_ids] = self.rng.integers(0, len(self.terrain.kinds), n)
            xy = self.terrain.tile_centre(self.level[env_ids], self.kind[env_ids])
        else:
            xy = self.rng.uniform(-1.0, 1.0, (n, 2))
        yaw = self.rng.uniform(-np.pi, np.pi, n) if not cfg.curriculum else self.rng.uniform(-0.3, 0.3, n)
        if self.spawn_pose is not None:
            xy, yaw = self.spawn_pose[env_ids, 0:2], self.spawn_pose[env_ids, 2]
        self.spawn_xy[env_ids] = xy
        ground = self.terrain.height_at(xy[:, 0], xy[:, 1])
        for j, e in enumerate(env_ids):
            d = self.scratch
            mujoco.mj_resetData(self.base_model, d)
            d.qpos[0:2] = xy[j]
            d.qpos[2] = ground[j] + robot.SPAWN_HEIGHT
            d.qpos[3:7] = (np.cos(yaw[j] / 2), 0.0, 0.0, np.sin(yaw[j] / 2))
            d.qpos[self.ids.qpos_adr] = robot.DEFAULT_JOINT_POS + self.rng.uniform(
                -cfg.init_noise, cfg.init_noise, 12
            )
            d.qvel[0:2] = self.rng.uniform(-0.2, 0.2, 2)
            mujoco.mj_getState(self.base_model, d, self.state[e], self.state_spec)
        # Commands and gait frequency (fixed per environment when an evaluation set them).
        vx, wz = S.draw_commands(self.rng, n, cfg, self.vx_max)
        freq = S.draw_frequencies(self.rng, n, cfg)
        if self.fixed_command is not None:
            vx, wz = self.fixed_command[env_ids, 0], self.fixed_command[env_ids, 2]
            freq = self.fixed_frequency[env_ids]
        self.command[env_ids] = np.stack([vx, np.zeros(n), wz], axis=1)
        theta = np.tile(self.gait.theta(), (n, 1))
        theta[:, THETA_PERIODS] = (1.0 / freq)[:, None]
        self.theta[env_ids] = theta
        self.phase.reset(env_ids, theta, clock=self.rng.uniform(0, 1, (n, 1)))
        self.last_action[env_ids] = 0.0
        self.last_target[env_ids] = robot.DEFAULT_JOINT_POS
        self.last_torque[env_ids] = 0.0
        self.vel_filtered[env_ids] = 0.0
        self.episode_length_buf[torch.as_tensor(env_ids)] = 0
        qpos = self.state[env_ids, self.qpos_cols]
        qvel = self.state[env_ids, self.qvel_cols]
        s0 = proprio_state(gravity_in_body(qpos[:, 3:7]), qvel[:, 3:6], qpos[:, self.ids.qpos_adr],
                           qvel[:, self.ids.dof_adr], cfg.obs)
        self.obs_builder.reset(env_ids, s0)

    def _resample_commands(self) -> None:
        """With ``command_resample_s``, give each env a new command (and, with
        ``frequency_resample``, a new gait frequency) every that many seconds of its episode,
        so the policy learns to change speed."""
        every = int(round(self.cfg.command_resample_s / self.cfg.control_dt))
        if every <= 0 or self.fixed_command is not None:
            return
        steps = self.episode_length_buf.numpy()
        ids = np.flatnonzero((steps > 0) & (steps % every == 0))
        if len(ids):
            vx, wz = S.draw_commands(self.rng, len(ids), self.cfg, self.vx_max)
            self.command[ids] = np.stack([vx, np.zeros(len(ids)), wz], axis=1)
            if self.cfg.frequency_resample:
                period = 1.0 / S.draw_frequencies(self.rng, len(ids), self.cfg)
                self.theta[ids, THETA_PERIODS] = period[:, None]
                self.phase.period[ids] = period[:, None]

    # ------------------------------------------------------------------ step
    def get_observations(self) -> TensorDict:
        return self._obs

    def _compute_obs(self, torque: np.ndarray, contact: np.ndarray, height: np.ndarray) -> TensorDict:
        n, cfg = self.num_envs, self.cfg
        qpos = self.state[:, self.qpos_cols]
        qvel = self.state[:, self.qvel_cols]
        grav = gravity_in_body(qpos[:, 3:7])
        q = qpos[:, self.ids.qpos_adr]
        qd = qvel[:, self.ids.dof_adr]
        s_noisy = proprio_state(grav, qvel[:, 3:6], q, qd, cfg.obs, self.rng)
        s_clean = proprio_state(grav, qvel[:, 3:6], q, qd, cfg.obs)
        g = self.phase.signal()
        freq = 1.0 / self.theta[:, THETA_PERIOD]
        actor = self.obs_builder.build(s_noisy, self.command, g, self.last_action, freq)
        split = cfg.obs.policy_dim
        lin_vel_b = vector_in_body(qpos[:, 3:7], qvel[:, 0:3])
        params = self.model_params[self.model_of_env]
        priv = np.concatenate(
            [
                # command, phase, last action (CRITIC_SHARED_DIM); without a phase input (EG) the critic keeps it
                s_clean, scale_command(self.command, cfg.obs), g, self.last_action,
                lin_vel_b * 2.0, (contact > robot.CONTACT_FORCE_N).astype(float),
                height[:, None] - cfg.reward.height_target,
                params[:, 0:1] / 4.0, params[:, 1:2] - 1.0, params[:, 2:4] - 1.0,
            ] + ([self.vel_filtered] if cfg.reward.velocity_filter_periods > 0 else [])
            + ([freq[:, None]] if cfg.obs.frequency_input else []),  # appended last: a checkpoint widens
            axis=1,
        )
        to_t = lambda a: torch.as_tensor(a, dtype=torch.float32)  # noqa: E731
        return TensorDict(
            {
                "policy": to_t(actor[:, :split]),
                "history": to_t(actor[:, split:]),
                "critic": to_t(priv),
                "estimator_target": to_t(np.concatenate([lin_vel_b, s_noisy], axis=1)),
            },
            batch_size=[n],
        )

    def _projectiles(self) -> None:
        cfg = self.cfg
        if cfg.projectile_rate <= 0:
            return
        hit = self.rng.random(self.num_envs) < cfg.projectile_rate * cfg.control_dt
        k = int(hit.sum())
        if k == 0:
            return
        ang = self.rng.uniform(-np.pi, np.pi, k)
        mass = self.nominal_trunk_mass + self.model_params[self.model_of_env[hit], 0] + robot.LEG_MASS
        dv = cfg.projectile_mass * cfg.projectile_speed / mass
        vadr = self.qvel_cols.start
        self.state[hit, vadr] += dv * np.cos(ang)
        self.state[hit, vadr + 1] += dv * np.sin(ang)

    def step(self, actions: torch.Tensor):
        """One 20 ms control step of every environment (rsl_rl VecEnv): action -> physics ->
        measurements -> rewards -> terminations -> logs and resets -> observation."""
        t_step = time.perf_counter()
        a, target = self._actions_to_targets(actions)
        states, sens = self._physics(target)
        m = self._measure(states, sens)
        terms = self._rewards(m)
        # Scaled by the control period, as in legged_gym, so returns stay O(10) and the
        # critic fits them quickly; the per-term logs stay in kernel units.
        reward = sum(terms.values()) * self.cfg.control_dt
        # copies: reset_idx zeroes these per env, and the step's own readings must not change
        self.last_torque = m["torque"].copy()
        self.last_action = a.copy()
        self.episode_length_buf += 1
        fell, time_out, diverged = self._terminations(m)
        reward = np.where(diverged, 0.0, reward)
        extras = self._log_and_reset(m, terms, fell, time_out, diverged, a)
        self._resample_commands()
        self._obs = self._compute_obs(m["torque"], m["foot_force"][:, -1], m["height"])
        self.timing["step_s"] += time.perf_counter() - t_step
        self.timing["steps"] += self.num_envs
        return self._obs, torch.as_tensor(reward, dtype=torch.float32), torch.as_tensor(fell | time_out), extras

    def _actions_to_targets(self, actions: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """Actions (N, 12) clipped as the runner clips them, and the joint targets (rad) they ask
        for, within the joint limits +- ``pd.target_margin`` (multigait_sim.pd.action_to_target)."""
        return action_to_target(actions.detach().cpu().numpy(), self.cfg.pd)

    def _physics(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Projectile hits, then one control period of physics with the latency schedule;
        returns the per-substep states (N, S, nstate) and sensor data (N, S, nsensordata)."""
        ctrl = delayed_targets(self.last_target, target, self.latency_steps, self.nsub)
        self._projectiles()
        models = [self.models[k] for k in self.model_of_env]
        t_phys = time.perf_counter()
        states, sens = self.rollout.rollout(
            models, self.datas, np.ascontiguousarray(self.state), np.ascontiguousarray(ctrl),
            nstep=self.nsub, skip_checks=True, state=self._roll_state, sensordata=self._roll_sens,
        )
        self.timing["physics_s"] += time.perf_counter() - t_phys
        self.state = states[:, -1].copy()
        self.last_target = target
        return states, sens

    def _measure(self, states: np.ndarray, sens: np.ndarray) -> dict:
        """What the rewards, terminations and logs read, from the step just taken."""
        ids = self.ids
        swing = self.phase.swing()  # the schedule during the step just taken
        self.phase.step(self.cfg.control_dt, self.theta)  # integrates: a changed theta never jumps the phase
        qpos = self.state[:, self.qpos_cols]
        qvel = self.state[:, self.qvel_cols]
        sd = lambda name: ids.sensor(sens, name)  # noqa: E731
        torque_sub = np.concatenate([sd(f"{a}_tau") for a in robot.ACTUATOR_NAMES], axis=-1)
        lin_vel_b = vector_in_body(qpos[:, 3:7], qvel[:, 0:3])
        return {
            "qpos": qpos, "qvel": qvel, "swing": swing, "grav": gravity_in_body(qpos[:, 3:7]),
            "lin_vel_b": lin_vel_b,
            "height": qpos[:, 2] - self.terrain.height_at(qpos[:, 0], qpos[:, 1]),
            "mass": robot.NOMINAL_MASS + self.model_params[self.model_of_env, 0],
            "sub_qvel": states[:, :, self.qvel_cols][:, :, ids.dof_adr],
            "torque_sub": torque_sub, "torque": torque_sub[:, -1],
            "foot_force": np.stack([sd(s)[..., 0] for s in robot.TOUCH_SENSORS], axis=-1),
            # A thigh or the trunk (and, where configured, a calf) on the ground at any substep.
            "body_contact": np.any(np.stack([sd(s)[..., 0] for s in self._touch], axis=-1)
                                   > robot.CONTACT_FORCE_N, axis=(1, 2)),
            "foot_vel": np.stack([sd(s) for s in robot.FOOTVEL_SENSORS], axis=-2),
        }

    def _rewards(self, m: dict) -> dict[str, np.ndarray]:
        """Each reward term (N,) in kernel units, keyed as in RewardConfig."""
        cfg, ids = self.cfg, self.ids
        vel, yaw_rate = m["lin_vel_b"], m["qvel"][:, 5]
        if cfg.reward.velocity_filter_periods > 0:
            tau = cfg.reward.velocity_filter_periods * self.theta[:, THETA_PERIOD]
            vel = self.vel_filtered = R.low_pass(self.vel_filtered, np.c_[vel[:, :2], yaw_rate], cfg.control_dt, tau)
            yaw_rate = vel[:, 2]
        m["errors"] = errors = {
            "velocity": R.velocity_error(self.command, vel, yaw_rate, cfg.reward.yaw_weight),
            "orientation": R.orientation_error(m["grav"]),
            "height": R.height_error(m["height"], cfg.reward.height_target),
            "swing": R.swing_force(m["foot_force"], m["swing"]),
            "stance": R.stance_velocity(m["foot_vel"], m["swing"]),
            "energy": R.cost_of_transport(m["sub_qvel"], m["torque_sub"], m["mass"],
                                          np.linalg.norm(m["lin_vel_b"][:, :2], axis=1)),
            "smooth": R.torque_rate(m["torque"], self.last_torque),
            "jointvel": R.joint_speed(m["qvel"][:, ids.dof_adr]),
        }
        return R.reward_terms(errors, cfg.reward)

    def _terminations(self, m: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(fell, time_out, diverged), each (N,) bool; see training.terminations."""
        diverged = TM.diverged(self.state, m["qvel"])
        fell = TM.fell(m["grav"][:, 2], m["height"], diverged,
                       m["body_contact"] if self.cfg.terminate_on_body_contact else None)
        off = TM.off_grid(m["qpos"][:, 0:2], self.terrain.origin, self.terrain.size_xy) if self.cfg.curriculum \
            else np.zeros(self.num_envs, bool)
        time_out = TM.time_out(self.episode_length_buf.numpy(), self.max_episode_length, off, fell)
        return fell, time_out, diverged

    def _command_curriculum(self, errors: np.ndarray) -> None:
        """Raise the forward command range's top by command_curriculum_step when the pooled
        finished episodes' mean speed error (m/s; ``errors`` (K,), one per episode) is under
        command_curriculum_error."""
        cfg = self.cfg
        if cfg.command_curriculum_episodes <= 0:
            ready, mean_err = len(errors) >= 8, float(np.mean(errors))
        else:
            self._curriculum_pool[0] += float(np.sum(errors))
            self._curriculum_pool[1] += len(errors)
            ready = self._curriculum_pool[1] >= cfg.command_curriculum_episodes
            mean_err = self._curriculum_pool[0] / self._curriculum_pool[1]
            if ready:
                self._curriculum_pool = [0.0, 0]
        if ready and mean_err < cfg.command_curriculum_error:
            self.vx_max = min(self.vx_max + cfg.command_curriculum_step, cfg.vx_range[1])

    def _log_and_reset(self, m: dict, terms: dict, fell: np.ndarray, time_out: np.ndarray, diverged: np.ndarray,
                       a: np.ndarray) -> dict:
        """Episode sums and logs, the command curriculum, resets of the finished environments,
        and the per-environment readings an evaluation takes (``extras["eval"]``)."""
        cfg = self.cfg
        for k in R.TERMS:
            self.episode_sums[k] += terms[k]
        self.vel_err_sum += np.abs(self.command[:, 0] - m["lin_vel_b"][:, 0])
        extras = {"time_outs": torch.as_tensor(time_out & ~fell), "log": {}}
        for band, r in metrics.speed_ratio_by_band(m["lin_vel_b"][:, 0], self.command[:, 0],
                                                   1.0 / self.theta[:, THETA_PERIOD],
                                                   cfg.freq_range).items():  # before the resets below
            extras["log"][f"/metrics/speed_ratio_{band}"] = r
        done_ids = np.flatnonzero(fell | time_out)
        if len(done_ids):
            steps = np.maximum(self.episode_length_buf.numpy()[done_ids], 1)
            for k in R.TERMS:
                extras["log"][f"/reward/{k}"] = float(np.mean(self.episode_sums[k][done_ids] / steps))
                self.episode_sums[k][done_ids] = 0.0
            extras["log"]["/episode/fall_rate"] = float(np.mean(fell[done_ids]))
            errors = self.vel_err_sum[done_ids] / steps
            self.vel_err_sum[done_ids] = 0.0
            if cfg.command_curriculum:
                self._command_curriculum(errors)
            extras["log"]["/curriculum/vx_max"] = self.vx_max
            extras["log"]["/curriculum/level"] = float(np.mean(self.level))
            if np.any(diverged):
                self.state[diverged] = 0.0
            self.reset_idx(done_ids)
        power = metrics.joint_power_terms(m["sub_qvel"], m["torque_sub"],
                                          self.model_damping[self.model_of_env][:, None], cfg.joint.frictionloss,
                                          self.model_pd_kd[self.model_of_env][:, None])
        power = {k: np.mean(v, axis=1) for k, v in power.items()}  # over the substeps
        extras["eval"] = {
            "lin_vel_b": m["lin_vel_b"], "fell": fell, "contact": m["foot_force"][:, -1] > robot.CONTACT_FORCE_N,
            "swing": m["swing"],
            "power": power["abs"], "power_terms": power, "mass": m["mass"], "joint_vel": m["qvel"][:, self.ids.dof_adr],
            "action": a, "errors": m["errors"], "body_contact": m["body_contact"],
        }
        for k in ("abs", "positive", "negative", "damping", "friction", "pd_damping"):
            extras["log"][f"/power/{k}"] = float(np.mean(power[k]))
        extras["log"]["/metrics/vel_error"] = float(np.mean(m["errors"]["velocity"]))
        extras["log"]["/metrics/cot"] = float(np.mean(m["errors"]["energy"]))
        extras["log"]["/metrics/body_contact"] = float(np.mean(m["body_contact"]))
        return extras
