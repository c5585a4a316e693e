"""ROS-free simulator core: the A1 in MuJoCo with the 1 kHz PD loop.

The sim node, the evaluation and the tests drive this class directly. One physics
step is ``SimConfig.timestep`` (1 ms); the PD law of multigait_sim.pd is evaluated by
MuJoCo at every step. A new joint target takes effect ``latency_ms`` after
``set_target`` (multigait_sim.pd.delayed_targets, the same code the training uses).
With no target yet received, the robot holds the nominal standing pose.

``set_command`` also takes joint torques (DESIGN.md, /joint_command's effort): with targets, a
feed-forward torque added to the PD law; without, the torque applied as it is, the PD off.
Both go through the same position servos, whose force is gain x ctrl + b0 + b1 q + b2 q_dot:
the feed-forward torque is the constant bias b0, and pure torque is gain = b1 = b2 = 0 with
b0 the torque. So the servo's force range clips the total at robot.TORQUE_LIMIT, the
``actuatorfrc`` sensors (Readings.tau) read what was applied, and the latency holds torques
as it holds targets.

A diverging simulation (NaN or |q_dot| beyond ``max_joint_speed``, or MuJoCo's
bad-acceleration warning) raises ``SimulationDiverged`` from ``step`` before any
reading of the bad state can be taken; ``reset`` restores a clean standing state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from multigait_msgs_py import robot
from multigait_sim import terrain as T
from multigait_sim.dynamics import JointDynamics, apply_joint_dynamics
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.pd import TARGET_MARGIN_FREE, PDConfig, apply_pd_gains, clip_target, delayed_targets, substeps

#: Command modes of the servos (Simulator.set_command): PD, PD + feed-forward torque, torque only.
MODE_PD, MODE_FEEDFORWARD, MODE_TORQUE = "pd", "pd+effort", "effort"

_BADQPOS = int(mujoco.mjtWarning.mjWARN_BADQPOS)
_BADQVEL = int(mujoco.mjtWarning.mjWARN_BADQVEL)
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)


class SimulationDiverged(RuntimeError):
    """The physics produced a non-finite or exploding state."""


@dataclass(frozen=True)
class SimConfig:
    """Simulator settings.

    Attributes:
        timestep: physics and PD step (s); 0.001 is the paper's 1 kHz.
        control_period: policy period (s) used by lock-step mode and the latency schedule.
        terrain: terrain name: flat, fractal, slope, gaps, discrete, course.
        seed: RNG seed (terrain generation, projectiles, initial noise).
        init_noise: rad; every reset draws each joint's position uniformly within this of the
            nominal pose (the gait policies' training resets with 0.1), from the seed's RNG; 0:
            the nominal pose exactly, and no draw, so the RNG's other streams are unchanged.
        latency_ms: action latency (ms), 0 to 20 in Table 2.
        motor_strength: torque multiplier (Table 2: 0.8 to 1.2).
        pd_factor: multiplier on kp and kd (Table 2: 0.9 to 1.1).
        payload: added trunk mass (kg).
        friction: ground and foot friction coefficient.
        max_joint_speed: |q_dot| (rad/s) beyond which the state counts as diverged.
        projectile_interval: seconds between projectile hits (0: none); section 4.2.3 uses 0.5 s.
        pd: PD gains.
        joint: passive joint dynamics (damping, friction loss, armature).
        stance_kd: PD damping (N m s/rad) of the safe stance (``enter_stance``), a real
            driver's damping mode: eight times the nominal kd, so the legs' motion dies out
            within a stride while kp holds the stance pose.
        stance_ramp_s: time (s) the safe stance takes to move the targets from where they
            were to the stance pose (no jump in the targets).
        stance_kp: PD stiffness (N m/rad) of the safe stance: twice the nominal kp, so legs
            loaded with half the robot's weight give under 0.2 rad.
        stance_crouch: how much lower the stance pose is than the nominal one: thighs
            +crouch and calves -2 crouch (rad), which keeps each foot near under its hip and
            lowers the trunk by about 5 cm.
        stance_abduction: hip abduction (rad, outward on every leg) of the stance pose
            against the nominal pose: a wider support polygon.
    """

    timestep: float = 0.001
    control_period: float = 0.02
    terrain: str = "flat"
    seed: int = 0
    init_noise: float = 0.0
    latency_ms: float = 0.0
    motor_strength: float = 1.0
    pd_factor: float = 1.0
    payload: float = 0.0
    friction: float = 1.0
    max_joint_speed: float = 1000.0
    projectile_interval: float = 0.0
    pd: PDConfig = field(default_factory=PDConfig)
    joint: JointDynamics = field(default_factory=JointDynamics)
    # Measured on the core (recipe-2 policies, 8 stop moments each, 3 s in the stance; falls =
    # trunk under 0.15 m or tilt over 30 deg): nominal pose, kp 20, kd 2: 1 of 8 falls at walk
    # 1.6 Hz 0.6 m/s and each trot at 0.6 m/s, slow roll-overs on two legs whose joints gave
    # 0.3-0.5 rad under the load; crouched 0.25 with kp 40, kd 4: 0 of 32 at walk and 0.6 m/s
    # trot (trunk at 0.21 m, tilt under 22 deg). A robot stopped at 1.5-2.5 m/s still tumbles in
    # 1-3 of 8 tries (trot 1.5 m/s: 2, gallop 1.5 m/s: 1, gallop 2.5 m/s: 3).
    stance_kd: float = 4.0
    stance_ramp_s: float = 0.3
    stance_kp: float = 40.0
    stance_crouch: float = 0.25
    stance_abduction: float = 0.0

    def stance_pose(self) -> np.ndarray:
        """Joint targets (rad, JOINT_NAMES order) of the safe stance: the nominal pose crouched by
        ``stance_crouch`` and the hips abducted by ``stance_abduction`` outward (negative on the
        right legs)."""
        pose = robot.DEFAULT_JOINT_POS.copy()
        pose[1::3] += self.stance_crouch
        pose[2::3] -= 2.0 * self.stance_crouch
        for i, leg in enumerate(robot.LEGS):
            pose[3 * i] += self.stance_abduction * (-1.0 if leg[1] == "R" else 1.0)
        return pose


@dataclass
class Readings:
    """One snapshot of the simulated robot (SI units, joint order JOINT_NAMES).

    time (s); q, qd, tau (12,); base_pos (3,) world; base_quat (4,) wxyz; lin_vel_b,
    ang_vel_b (3,) body frame; lin_acc_b (3,) accelerometer incl. gravity (m/s^2);
    foot_force (4,) normal force (N); contact (4,) bool; off_foot_force (9,) normal force (N)
    of ground contacts on the thighs and calves and the trunk (robot.OFF_FOOT_TOUCH_SENSORS).
    """

    time: float
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    base_pos: np.ndarray
    base_quat: np.ndarray
    lin_vel_b: np.ndarray
    ang_vel_b: np.ndarray
    lin_acc_b: np.ndarray
    foot_force: np.ndarray
    contact: np.ndarray
    off_foot_force: np.ndarray


def make_terrain(name: str, seed: int = 0) -> T.Terrain | None:
    """Terrain by name (section 4.2.3's test terrains); None for the flat plane of the scene."""
    if name == "flat":
        return None
    rng = np.random.default_rng(seed)
    params = T.COURSE_PARAMS
    if name == "course":
        return T.test_course(seed)
    kind = {"fractal": "fractal", "slope": "slope", "gaps": "gaps", "discrete": "platforms"}.get(name)
    if kind is None:
        raise ValueError(f"unknown terrain {name!r}; expected flat, fractal, slope, gaps, discrete or course")
    n = 241
    h = T.make_tile(kind, 1.0, n, 0.05, params, rng)
    return T.Terrain(h, 0.05, (-6.0, -6.0))


class Simulator:
    """Single A1 in MuJoCo at 1 kHz (see module docstring)."""

    def __init__(self, config: SimConfig = SimConfig()):
        self.config = config
        spec = load_spec()
        self.terrain = make_terrain(config.terrain, config.seed)
        if self.terrain is not None:
            self.terrain.add_to_spec(spec, friction=config.friction)
        self.model = spec.compile()
        m = self.model
        m.opt.timestep = config.timestep
        self.ids = RobotIds.from_model(m)
        apply_pd_gains(m, self.ids.actuator, config.pd, config.motor_strength, config.pd_factor)
        apply_joint_dynamics(m, self.ids.dof_adr, config.joint)
        m.geom_friction[:, 0] = config.friction
        m.body_mass[self.ids.trunk_body] += config.payload
        self.mass = float(np.sum(m.body_mass))
        self.data = mujoco.MjData(m)
        self.steps_per_control = substeps(config.timestep, config.control_period)
        self.delay_steps = int(round(config.latency_ms * 1e-3 / config.timestep))
        self.rng = np.random.default_rng(config.seed)
        self._sensor = {name: slice(a, a + d) for name, (a, d) in self.ids.sensor_adr.items()}
        adr = self.ids.sensor_adr
        self._tau_idx = np.array([adr[f"{a}_tau"][0] for a in robot.ACTUATOR_NAMES])
        self._touch_idx = np.array([adr[t][0] for t in robot.TOUCH_SENSORS])
        self._off_foot_idx = np.array([adr[t][0] for t in robot.OFF_FOOT_TOUCH_SENSORS])
        self._accel = self._sensor["accel"]
        # Contiguous index ranges let the hot path use slices instead of fancy indexing.
        self._qpos_sl = self._as_slice(self.ids.qpos_adr)
        self._qvel_sl = self._as_slice(self.ids.dof_adr)
        self._ctrl_sl = self._as_slice(self.ids.actuator)
        self._pd_gain = m.actuator_gainprm[self._ctrl_sl, 0].copy()
        self._pd_bias = m.actuator_biasprm[self._ctrl_sl, 0:3].copy()
        self.reset()

    @staticmethod
    def _as_slice(idx: np.ndarray):
        idx = np.asarray(idx)
        if len(idx) and np.all(np.diff(idx) == 1):
            return slice(int(idx[0]), int(idx[-1]) + 1)
        return idx

    # ---------------------------------------------------------------- control
    def reset(self, base_xy: tuple[float, float] = (0.0, 0.0), yaw: float = 0.0) -> None:
        """Standing pose at rest, target = nominal pose, time 0."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        ground = 0.0 if self.terrain is None else float(self.terrain.height_at(*base_xy))
        d.qpos[0:3] = (base_xy[0], base_xy[1], ground + robot.SPAWN_HEIGHT)
        d.qpos[3:7] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        d.qpos[self.ids.qpos_adr] = robot.DEFAULT_JOINT_POS
        if self.config.init_noise > 0:
            noisy = robot.DEFAULT_JOINT_POS + self.rng.uniform(-self.config.init_noise, self.config.init_noise, 12)
            d.qpos[self.ids.qpos_adr] = np.clip(noisy, robot.JOINT_LOWER, robot.JOINT_UPPER)
        self.target = robot.DEFAULT_JOINT_POS.copy()
        self._schedule = np.zeros((0, 12))
        self._sched_i = 0
        d.ctrl[self._ctrl_sl] = self.target
        self.step_count = 0
        self.has_command = False
        self.in_stance = False
        self._apply_gains(self.config.pd.kd)
        self.mode = MODE_PD
        self.effort = np.zeros(12)
        # Servo settings (gain, bias) waiting out the latency, oldest first, with the step count
        # at which each takes effect.
        self._pending_servo: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._next_projectile = self.config.projectile_interval
        mujoco.mj_forward(m, d)

    def set_target(self, q_target: np.ndarray) -> None:
        """New joint position targets (12,) rad, clamped to the joint range widened by
        multigait_sim.pd.TARGET_MARGIN_FREE (what a motor driver takes; the policy side clips to
        its own margin, PDConfig.target_margin); effective after the latency."""
        self.set_command(q_target, None)

    def set_command(self, q_target: np.ndarray | None = None, effort: np.ndarray | None = None) -> None:
        """A joint command, effective after the latency (module docstring).

        q_target (12,) rad as in ``set_target``; effort (12,) N m, clipped to
        robot.TORQUE_LIMIT and scaled by ``motor_strength``. Targets only: the PD law. Both:
        the PD law plus the effort (the sum clipped at the torque limit). Effort only: the
        effort as it is, no PD (``target`` keeps the last target). Leaves the safe stance.
        """
        if q_target is None and effort is None:
            raise ValueError("a joint command needs targets, effort or both")
        if q_target is not None:
            q_target = np.asarray(q_target, float)
            if q_target.shape != (12,) or not np.all(np.isfinite(q_target)):
                raise ValueError(f"joint target must be 12 finite numbers, got {q_target!r}")
        if effort is not None:
            effort = np.asarray(effort, float)
            if effort.shape != (12,) or not np.all(np.isfinite(effort)):
                raise ValueError(f"joint effort must be 12 finite numbers, got {effort!r}")
            effort = np.clip(effort, -robot.TORQUE_LIMIT, robot.TORQUE_LIMIT)
        if self.in_stance:
            self.in_stance = False
            self._apply_gains(self.config.pd.kd)
            self.mode = MODE_PD
        mode = MODE_PD if effort is None else MODE_TORQUE if q_target is None else MODE_FEEDFORWARD
        if mode != MODE_PD or self.mode != MODE_PD:
            gain, bias = self._pd_gain.copy(), self._pd_bias.copy()
            if mode == MODE_TORQUE:
                gain[:] = 0.0
                bias[:] = 0.0
            if effort is not None:
                bias[:, 0] = self.config.motor_strength * effort
            self._pending_servo.append((self.step_count + self.delay_steps, gain, bias))
        self.mode = mode
        self.effort = np.zeros(12) if effort is None else effort
        if q_target is not None:
            new = clip_target(q_target, TARGET_MARGIN_FREE)
            self._schedule = delayed_targets(self.target, new, self.delay_steps, self.delay_steps + 1)[0]
            self._sched_i = 0
            self.target = new
        self.has_command = True

    def enter_stance(self) -> None:
        """The safe stance of a driver whose controller went silent: targets ramp from the
        ones in force to ``config.stance_pose()`` (crouched) over ``stance_ramp_s`` with the PD
        gains set to ``stance_kp``, ``stance_kd``; ``set_target`` leaves it (nominal gains, the
        new target)."""
        if self.in_stance:
            return
        self.in_stance = True
        # From inside the joint range: a free-target policy's last target may lie past a stop.
        self._stance_from = clip_target(self.data.ctrl[self._ctrl_sl].copy())
        self._stance_t0 = float(self.data.time)
        self._stance_pose = self.config.stance_pose()
        self._schedule = np.zeros((0, 12))
        self._pending_servo = []
        self.mode, self.effort = MODE_PD, np.zeros(12)
        self._apply_gains(self.config.stance_kd, self.config.stance_kp)

    def _apply_gains(self, kd: float, kp: float | None = None) -> None:
        cfg = self.config
        kp = cfg.pd.kp if kp is None else kp
        apply_pd_gains(self.model, self.ids.actuator, PDConfig(kp, kd, cfg.pd.action_scale),
                       cfg.motor_strength, cfg.pd_factor)

    def step(self) -> None:
        """One physics + PD step. Raises SimulationDiverged on a bad state."""
        m, d = self.model, self.data
        if self.in_stance:
            a = min((d.time - self._stance_t0) / max(self.config.stance_ramp_s, 1e-9), 1.0)
            self.target = self._stance_from + a * (self._stance_pose - self._stance_from)
            d.ctrl[self._ctrl_sl] = self.target
        elif self._sched_i < len(self._schedule):
            # The schedule holds the previous target for the latency, then the new one.
            d.ctrl[self._ctrl_sl] = self._schedule[self._sched_i]
            self._sched_i += 1
        while self._pending_servo and self._pending_servo[0][0] <= self.step_count:
            _, gain, bias = self._pending_servo.pop(0)
            m.actuator_gainprm[self._ctrl_sl, 0] = gain
            m.actuator_biasprm[self._ctrl_sl, 0:3] = bias
        if self.config.projectile_interval > 0 and d.time >= self._next_projectile:
            self._projectile()
            self._next_projectile += self.config.projectile_interval
        warn = d.warning
        before = warn[_BADQPOS].number + warn[_BADQVEL].number + warn[_BADQACC].number
        mujoco.mj_step(m, d)
        self.step_count += 1
        # On a NaN or huge qpos/qvel/qacc MuJoCo resets mjData itself and only counts a
        # warning, so the counters are the reliable signal; the speed check (false for NaN
        # too) catches exploding states it lets through.
        after = warn[_BADQPOS].number + warn[_BADQVEL].number + warn[_BADQACC].number
        if after != before or not np.abs(d.qvel).max() <= self.config.max_joint_speed:
            raise SimulationDiverged(
                f"simulation diverged at t={d.time:.3f} s (max |qvel| = {np.nanmax(np.abs(d.qvel)):.3g})"
            )

    def step_control(self) -> None:
        """One control period of physics steps."""
        for _ in range(self.steps_per_control):
            self.step()

    def _projectile(self) -> None:
        """A 0.1 kg sphere at 40 m/s from a random horizontal direction, as an impulse on the trunk."""
        ang = self.rng.uniform(-np.pi, np.pi)
        dv = 0.1 * 40.0 / self.mass
        self.data.qvel[0] += dv * np.cos(ang)
        self.data.qvel[1] += dv * np.sin(ang)

    # --------------------------------------------------------------- readings
    @property
    def time(self) -> float:
        return float(self.data.time)

    def readings(self) -> Readings:
        d = self.data
        sd = d.sensordata
        qpos, qvel = d.qpos, d.qvel
        quat = qpos[3:7].copy()
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        force = sd[self._touch_idx]
        return Readings(
            time=float(d.time),
            q=qpos[self._qpos_sl].copy(),
            qd=qvel[self._qvel_sl].copy(),
            tau=sd[self._tau_idx],
            base_pos=qpos[0:3].copy(),
            base_quat=quat,
            lin_vel_b=rot.reshape(3, 3).T @ qvel[0:3],
            ang_vel_b=qvel[3:6].copy(),
            lin_acc_b=sd[self._accel].copy(),
            foot_force=force,
            contact=force > robot.CONTACT_FORCE_N,
            off_foot_force=sd[self._off_foot_idx],
        )

    def foot_positions(self) -> np.ndarray:
        """World positions (4, 3) m of the foot centres, FR, FL, RR, RL."""
        return self.data.geom_xpos[self.ids.foot_geoms].copy()

    def height_map(self, xs: np.ndarray = T.HEIGHT_MAP_XS, ys: np.ndarray = T.HEIGHT_MAP_YS) -> np.ndarray:
        """Trunk height (m) above the ground at body-frame grid offsets xs (nx,), ys (ny,), (ny, nx):
        multigait_sim.terrain.height_map for this robot."""
        d = self.data
        yaw = 2.0 * np.arctan2(d.qpos[6], d.qpos[3])
        return T.height_map(self.terrain, d.qpos[None, 0:3], np.array([yaw]), xs, ys)[0]
