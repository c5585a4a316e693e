"""The convex-MPC controller (di Carlo et al. 2018): joint torques from the robot's state.

``MPCController.torques`` is called at the joint loop's rate (1 kHz on the core). It keeps the
gait clock, solves the ground-force QP (multigait_control.mpc.srb) at ``MPCConfig.mpc_rate``,
and between solves turns the held forces into joint torques with the current Jacobians:
stance legs tau = -J^T R^T f (f the ground's force on the robot, world frame; the leg pushes
with -f), swing legs tau = J^T (Kp e + Kd e_dot) towards a Raibert footstep along
multigait_control.mpc.gait.swing_reference; every leg also gets the torques that hold its
links against gravity (MPCConfig.gravity_compensation), without which a stance foot pushes
the commanded force plus part of its leg's weight. The contacts follow the schedule; no touch-down
detection. Frames: world z up; the trunk frame is the trunk's body frame (x forward).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

from multigait_control.mpc import srb
from multigait_control.mpc.config import MPCConfig
from multigait_control.mpc.gait import GaitSchedule, raibert_footstep, swing_reference
from multigait_control.mpc.kinematics import FOOT_RADIUS, gravity_torques, leg_kinematics, nominal_foot_positions
from multigait_msgs_py.robot import GRAVITY, NOMINAL_MASS, TORQUE_LIMIT


@dataclass
class BaseState:
    """The trunk's state: pos (3,) m world (trunk frame origin), quat (4,) wxyz, lin_vel_b and
    ang_vel_b (3,) m/s and rad/s in the trunk frame (what /odom carries)."""

    pos: np.ndarray
    quat: np.ndarray
    lin_vel_b: np.ndarray
    ang_vel_b: np.ndarray


@dataclass
class MPCStats:
    """What the controller did, for tuning by measurement.

    solves, failures (QP without a solution: the last forces held); solve_s (s, wall time of
    each solve); fz_peak (N) the largest first-step normal force; saturated: first-step stance
    forces at f_max; at_cone: first-step stance forces on the friction cone's edge; stance:
    first-step stance forces counted; swing_err2, swing_ticks: the summed squared Cartesian
    error (m^2) of the swing feet against their trajectories, and the ticks summed;
    touchdown_gap (m): each foot's height above its footstep when the schedule puts it down;
    touchdown_vel (m/s): its world velocity (x, y, z) then.
    """

    solves: int = 0
    failures: int = 0
    solve_s: list = field(default_factory=list)
    fz_peak: float = 0.0
    saturated: int = 0
    at_cone: int = 0
    stance: int = 0
    swing_err2: float = 0.0
    swing_ticks: int = 0
    touchdown_gap: list = field(default_factory=list)
    touchdown_vel: list = field(default_factory=list)

    def swing_rms(self) -> float:
        """Root mean squared swing-foot tracking error (m)."""
        return float(np.sqrt(self.swing_err2 / self.swing_ticks)) if self.swing_ticks else float("nan")


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler_zyx(rot: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) rad of a rotation matrix, z-y-x convention."""
    return np.array([np.arctan2(rot[2, 1], rot[2, 2]), -np.arcsin(np.clip(rot[2, 0], -1.0, 1.0)),
                     np.arctan2(rot[1, 0], rot[0, 0])])


class MPCController:
    """Convex MPC for the A1 trot (module docstring); one instance per run."""

    def __init__(self, config: MPCConfig = MPCConfig(), mass: float | None = None):
        self.cfg = config
        self.mass = float(mass if mass is not None else config.mass if config.mass is not None else NOMINAL_MASS)
        self.inertia = np.diag(config.inertia)
        self.com_offset = np.asarray(config.com_offset, float)
        self.qp = srb.ForceQP(config.horizon, config.mu, config.f_min, config.f_max, config.weight_force)
        self.weights = srb.state_weights(config.weight_theta, config.weight_pos, config.weight_omega,
                                         config.weight_vel)
        self.kp, self.kd = np.asarray(config.kp_swing, float), np.asarray(config.kd_swing, float)
        self.kd_stance = np.asarray(config.kd_stance, float)
        self.shoulders = nominal_foot_positions(0.0)
        self.stats = MPCStats()
        self.schedule: GaitSchedule | None = None

    def _start(self, t: float, com: np.ndarray, yaw: float) -> None:
        c = self.cfg
        self.schedule = GaitSchedule(c.gait_period, c.duty_factor, c.phase_offsets, t + c.stand_time)
        self.p_des = com[:2].copy()
        self.yaw_des = yaw
        self.t_solve = -np.inf
        self.t_last = t
        self.forces = np.zeros((c.horizon, 4, 3))
        self.forces[:, :, 2] = self.mass * GRAVITY / 4
        self.liftoff = np.zeros((4, 3))
        self.footstep = np.zeros((4, 3))
        self.was_stance = np.ones(4, bool)
        self.v_int = np.zeros(2)

    def torques(self, t: float, q: np.ndarray, qd: np.ndarray, base: BaseState, command) -> np.ndarray:
        """Joint torques (12,) N m, clipped to robot.TORQUE_LIMIT, at time t (s) for joint angles q,
        velocities qd (12,) and the trunk's state; command (vx, vy, yaw rate) in m/s, m/s, rad/s,
        trunk heading frame."""
        c = self.cfg
        rot = quat_to_matrix(base.quat)
        v_w = rot @ np.asarray(base.lin_vel_b, float)
        w_b = np.asarray(base.ang_vel_b, float)
        pos = np.asarray(base.pos, float)
        feet_b, jac = leg_kinematics(q)
        feet_w = pos + feet_b @ rot.T
        theta = euler_zyx(rot)
        com = pos + rot @ self.com_offset
        if self.schedule is None:
            self._start(t, com, theta[2])
        cmd = np.asarray(command, float)
        rz = srb.rot_z(theta[2])
        v_cmd_w = rz @ np.array([cmd[0], cmd[1], 0.0])
        # The references integrate the command, bounded to lie near the trunk.
        step = t - self.t_last
        self.t_last = t
        self.p_des = np.clip(self.p_des + v_cmd_w[:2] * step, com[:2] - c.max_pos_error, com[:2] + c.max_pos_error)
        self.yaw_des = theta[2] + np.clip(self.yaw_des + cmd[2] * step - theta[2], -0.1, 0.1)
        if c.velocity_integral_gain > 0:
            v_err = cmd[:2] - (rz.T @ v_w)[:2]
            self.v_int = np.clip(self.v_int + c.velocity_integral_gain * v_err * step,
                                 -c.velocity_integral_max, c.velocity_integral_max)
        v_ref_w = rz @ np.array([cmd[0] + self.v_int[0], cmd[1] + self.v_int[1], 0.0])

        sched = self.schedule
        phase = sched.phase(t)
        stance = (phase < c.duty_factor) | (t < sched.t0)
        lift = self.was_stance & ~stance
        land = ~self.was_stance & stance
        self.liftoff[lift] = feet_w[lift]
        for i in np.flatnonzero(land):
            self.stats.touchdown_gap.append(float(feet_w[i, 2] - self.footstep[i, 2]))
        self.was_stance = stance
        self._plan_footsteps(phase, stance, pos, rot, v_w, v_cmd_w, cmd[2])

        # Also at every touch-down and lift-off: a foot that lands between two solves would
        # otherwise push nothing until the next (up to 1 / mpc_rate s of its stance).
        if t - self.t_solve >= 1.0 / c.mpc_rate - 1e-9 or (lift.any() or land.any()):
            self._solve(t, theta, com, rot @ w_b, v_w, v_ref_w, cmd[2], feet_w, stance)
        k = min(int((t - self.t_solve) / c.dt), c.horizon - 1)

        vel_b = np.einsum("lij,lj->li", jac, np.asarray(qd, float).reshape(4, 3))
        # Velocity (trunk frame) a foot fixed in the world has relative to the trunk.
        still_b = -(v_w @ rot) - feet_b @ srb.skew(w_b).T
        for i in np.flatnonzero(land):
            self.stats.touchdown_vel.append(rot @ (vel_b[i] - still_b[i]))
        force_b = -(self.forces[k] @ rot)
        if self.kd_stance.any():
            force_b += self.kd_stance * (still_b - vel_b)
        for i in np.flatnonzero(~stance):
            s = (phase[i] - c.duty_factor) / (1.0 - c.duty_factor)
            p_ref, v_ref = swing_reference(self.liftoff[i], self.footstep[i], s, sched.swing_time, c.swing_height)
            e = (p_ref - pos) @ rot - feet_b[i]
            e_dot = v_ref @ rot + still_b[i] - vel_b[i]
            force_b[i] = self.kp * e + self.kd * e_dot
            self.stats.swing_err2 += float(e @ e)
            self.stats.swing_ticks += 1
        tau = np.einsum("lji,lj->li", jac, force_b).reshape(12)
        if c.gravity_compensation:
            tau += gravity_torques(q, rot[2] * -GRAVITY)
        return np.clip(tau, -TORQUE_LIMIT, TORQUE_LIMIT)

    def _plan_footsteps(self, phase, stance, pos, rot, v_w, v_cmd_w, yaw_rate) -> None:
        """Footsteps (world) of the feet now in swing, re-planned every tick until touch-down."""
        c, sched = self.cfg, self.schedule
        for i in np.flatnonzero(~stance):
            remaining = (1.0 - phase[i]) * sched.period
            hip = pos + rot @ self.shoulders[i]
            xy = raibert_footstep(hip[:2], v_w[:2], v_cmd_w[:2], yaw_rate, remaining, sched.stance_time,
                                  c.body_height, c.raibert_gain, c.max_step)
            self.footstep[i] = (xy[0], xy[1], self.liftoff[i, 2])

    def _solve(self, t, theta, com, w_w, v_w, v_cmd_w, yaw_rate, feet_w, stance) -> None:
        c = self.cfg
        n, dt = c.horizon, c.dt
        steps = dt * np.arange(1, n + 1)
        x0 = np.concatenate([theta, com, w_w, v_w, [GRAVITY]])
        x_ref = np.zeros((n, srb.NX))
        x_ref[:, 2] = self.yaw_des + yaw_rate * steps
        x_ref[:, 3:5] = self.p_des + v_cmd_w[:2] * steps[:, None]
        x_ref[:, 5] = c.body_height + self.com_offset[2]
        x_ref[:, 8] = yaw_rate
        x_ref[:, 9:12] = v_cmd_w
        x_ref[:, 12] = GRAVITY
        contact = self.schedule.horizon(t, n, dt)
        # Contact points: stance feet where they are, swing feet at their footsteps.
        points = np.where(stance[:, None], feet_w, self.footstep)
        points = points - np.array([0.0, 0.0, FOOT_RADIUS])
        com_path = np.concatenate([com[None], x_ref[:-1, 3:6]])  # the CoM at each step's start
        r = points[None] - com_path[:, None]
        a = srb.state_matrix(theta[2], dt)
        b = srb.input_matrices(theta[2], r, self.mass, self.inertia, dt)
        t0 = _time.perf_counter()
        f = self.qp.solve(x0, x_ref, a, b, self.weights, contact)
        st = self.stats
        st.solve_s.append(_time.perf_counter() - t0)
        st.solves += 1
        self.t_solve = t
        if f is None:
            st.failures += 1
            return
        self.forces = f
        on = contact[0]
        fz = f[0, on, 2]
        st.stance += int(on.sum())
        st.fz_peak = max(st.fz_peak, float(fz.max(initial=0.0)))
        st.saturated += int(np.sum(fz >= c.f_max - 1e-3))
        horiz = np.maximum(np.abs(f[0, on, 0]), np.abs(f[0, on, 1]))
        st.at_cone += int(np.sum(horiz >= c.mu * fz - 1e-3 * np.maximum(fz, 1.0)))
