"""The convex MPC's settings (di Carlo et al. 2018), one frozen dataclass."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MPCConfig:
    """Convex-MPC baseline settings. SI units; vectors are tuples.

    Model (single rigid body):
        mass: robot mass (kg); None: the simulated model's (Simulator.mass, 12.45 kg).
        inertia: principal inertia (kg m^2) about the CoM in the trunk frame, legs included,
            at the standing pose. Measured on models/a1.xml (composite of all bodies, standing:
            0.193, 0.380, 0.461, products under 0.008); the trunk alone is 0.016, 0.038, 0.046.
        com_offset: the whole robot's CoM in the trunk frame (m), standing (measured likewise).

    Prediction and QP:
        horizon: prediction steps.
        dt: prediction step (s); horizon x dt is the look-ahead (0.3 s, one trot stride).
        mpc_rate: how often the QP is solved (Hz, 30 to 100); the forces of the last solution's
            first step are held between solves.
        weight_theta, weight_pos, weight_omega, weight_vel: state weights on roll, pitch, yaw
            (1/rad^2), position (1/m^2), angular velocity (s^2/rad^2) and velocity (s^2/m^2), world frame.
        weight_force: weight on the squared ground forces (1/N^2), di Carlo's alpha. At 1e-5
            the last steps' forces droop (they only reach the last state) and the first step's
            rise to make up: a standing robot's first-step feet carry 1.2 % more than m g / 4;
            at 1e-6, 0.02 %.
        mu: friction coefficient of the pyramid cone |f_x|, |f_y| <= mu f_z (the ground's is 1.0).
        f_min, f_max: bounds on a stance foot's normal force (N); a swing foot's force is 0.
        max_pos_error: how far (m) the horizontal position reference may lead or trail the
            trunk; the reference integrates the command, so a lag is made up, within this bound.
        velocity_integral_gain: integral action on the velocity error (1/s): the MPC's velocity
            reference is the command plus gain x the integrated error (heading frame), bounded
            by velocity_integral_max (m/s); 0 is di Carlo's MPC, which tracks by its weights alone.
            Measured (8 s runs, last 5 s): at 0 the trot runs 12, 8 and 8 % slow at 0.375, 0.9 and
            1.5 m/s (unmodelled forces, about 4 N at 0.9 m/s, against a proportional response);
            at 1 within 0.3 %, at 3 within 0.03 % (RMSE 0.013, 0.028, 0.050 m/s).
        body_height: trunk height (m, trunk frame origin above the ground) the MPC holds.

    Gait (periodic trot) and swing legs:
        stand_time: time (s) on all four feet after the controller starts, before the trot.
        gait_period: stride period (s).
        duty_factor: share of the stride a foot is on the ground.
        phase_offsets: each leg's phase offset (share of the stride), FR, FL, RR, RL; a trot
            pairs FR with RL and FL with RR.
        swing_height: foot lift (m) above the lift-off height at mid-swing.
        raibert_gain: Raibert's velocity feedback (s): the footstep moves by
            raibert_gain x (v - v_command) on top of v x stance time / 2 (MIT Cheetah's 0.03;
            0.1 and 0.2 tracked no better at 0.375 and 1.5 m/s).
        max_step: bound (m) on the footstep's horizontal offset from under the thigh joint.
        kp_swing, kd_swing: Cartesian PD of a swing foot (N/m, N s/m), trunk frame x, y, z;
            torques through the leg Jacobian, tau = J^T (kp e + kd e_dot). Measured at 1.5 m/s
            (6 s runs): at 500 / 10 the feet trail their trajectories by 6.3 cm RMS, land 5 cm
            late at 2.2 m/s, and only 74 % of the scheduled stance is on the ground, the
            landing impulses braking the trot by 24 N that the model does not see; at 1000 / 20,
            3.6 cm and 84 %; at 4000 / 60, 1.3 cm, 0.4 m/s at touch-down and 98 %.
        kd_stance: Cartesian damping (N s/m) added to a stance foot's force, trunk frame:
            what damps the leg's own motion, which the rigid-body model does not see.
        gravity_compensation: add the torques that hold each leg's links against gravity
            (kinematics.gravity_torques). Measured at 1.5 m/s without it: the feet's summed
            force exceeds the commanded by 25 N upwards and falls 24 N short forwards.
    """

    mass: float | None = None
    inertia: tuple[float, float, float] = (0.193, 0.380, 0.461)
    com_offset: tuple[float, float, float] = (-0.012, 0.0016, -0.019)
    horizon: int = 10
    dt: float = 0.03
    mpc_rate: float = 50.0
    weight_theta: tuple[float, float, float] = (2.0, 2.0, 1.0)
    weight_pos: tuple[float, float, float] = (2.0, 2.0, 50.0)
    weight_omega: tuple[float, float, float] = (0.05, 0.05, 0.3)
    weight_vel: tuple[float, float, float] = (1.0, 1.0, 0.2)
    weight_force: float = 1e-6
    mu: float = 0.6
    f_min: float = 0.0
    f_max: float = 150.0
    max_pos_error: float = 0.05
    velocity_integral_gain: float = 3.0
    velocity_integral_max: float = 0.3
    body_height: float = 0.28
    stand_time: float = 0.3
    gait_period: float = 0.3
    duty_factor: float = 0.5
    phase_offsets: tuple[float, float, float, float] = (0.0, 0.5, 0.5, 0.0)
    swing_height: float = 0.08
    raibert_gain: float = 0.03
    max_step: float = 0.25
    kp_swing: tuple[float, float, float] = (4000.0, 4000.0, 4000.0)
    kd_swing: tuple[float, float, float] = (60.0, 60.0, 60.0)
    kd_stance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity_compensation: bool = True

    def __post_init__(self):
        if self.horizon < 1 or self.dt <= 0:
            raise ValueError("horizon must be >= 1 and dt > 0")
        if not 30.0 <= self.mpc_rate <= 1000.0:
            raise ValueError(f"mpc_rate {self.mpc_rate} Hz must be at least 30")
        if not 0.0 < self.duty_factor < 1.0 or self.gait_period <= 0:
            raise ValueError("duty_factor must be in (0, 1) and gait_period > 0")
        if not (self.mu > 0 and 0 <= self.f_min < self.f_max):
            raise ValueError("need mu > 0 and 0 <= f_min < f_max")
