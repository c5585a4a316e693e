"""Evaluation metrics of section 4.2, shared by training, the demo, the bag analysis and evaluation.

CoT (eqs. 15, 24) is sum_j |q_dot_j tau_j| / (m g max(|v|, COT_SPEED_FLOOR)): summed
absolute joint powers (section 3.3.2), so negative work never cancels positive work,
with a floor on the speed because CoT is unbounded at standstill.
"""

from __future__ import annotations

import numpy as np

from multigait_msgs_py.robot import CALF_LENGTH, GRAVITY, JOINTS_PER_LEG, LEGS, THIGH_LENGTH

#: Floor on |v| in the CoT denominator (m/s).
COT_SPEED_FLOOR = 0.1


def joint_power(joint_vel: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """sum_j |q_dot_j tau_j| (W) over the last axis; (..., 12) -> (...)."""
    return np.sum(np.abs(np.asarray(joint_vel) * np.asarray(torque)), axis=-1)


def cost_of_transport(power: np.ndarray, mass: np.ndarray | float, speed: np.ndarray) -> np.ndarray:
    """Dimensionless CoT from joint power (W), mass (kg) and speed (m/s), elementwise."""
    return np.asarray(power) / (np.asarray(mass) * GRAVITY * np.maximum(np.abs(speed), COT_SPEED_FLOOR))


def mean_cot(power: np.ndarray, mass: float, speed: np.ndarray) -> float:
    """CoT of a whole segment: mean power over (m g mean speed), the energy per distance form."""
    return float(np.mean(power) / (mass * GRAVITY * max(abs(float(np.mean(speed))), COT_SPEED_FLOOR)))


def tracking_rmse(v: np.ndarray, v_cmd: np.ndarray) -> float:
    """Root mean squared velocity tracking error (m/s)."""
    e = np.asarray(v, float) - np.asarray(v_cmd, float)
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def joint_velocity_ratio(qd: np.ndarray, switch_step: int, dt: float, window_s: float = 1.0,
                         joints: np.ndarray | None = None) -> float:
    """Section 4.2.4's safety figure for one gait switch: max |q_dot| over the ``window_s`` s
    from the switch over max |q_dot| over the ``window_s`` s after those.

    ``qd`` (T, 12) joint velocities (rad/s) sampled every ``dt`` s; ``switch_step``: the first
    sample after the switch; ``joints``: the joints to take the max over (all by default).
    nan when the trace ends before the second window does or the second window is still.
    """
    w = int(round(window_s / dt))
    a = np.abs(np.asarray(qd, float))
    if joints is not None:
        a = a[:, joints]
    if switch_step < 0 or switch_step + 2 * w > len(a):
        return float("nan")
    first, second = a[switch_step:switch_step + w].max(), a[switch_step + w:switch_step + 2 * w].max()
    return float(first / second) if second > 0 else float("nan")


#: Commands below this speed (m/s) are left out of a speed ratio: near standstill it is noise.
SPEED_RATIO_MIN_COMMAND = 0.05


def speed_ratio_by_band(v: np.ndarray, v_cmd: np.ndarray, freq: np.ndarray, freq_range: tuple[float, float],
                        min_command: float = SPEED_RATIO_MIN_COMMAND) -> dict[str, float]:
    """Forward speed over command, sum v / sum v_cmd, in the low and high half of ``freq_range``.

    ``v``, ``v_cmd`` (m/s) and ``freq`` (Hz) are (n,) per environment; samples with ``v_cmd <
    min_command`` are left out. Returns {"low": r, "high": r} with the bands that hold a sample
    (a gait frequency at the midpoint counts as high). Why per band: one mean hides a policy that
    undershoots at its slow frequencies and overshoots at its fast ones.
    """
    v, v_cmd, freq = (np.asarray(x, float).reshape(-1) for x in (v, v_cmd, freq))
    keep = v_cmd >= min_command
    high = freq >= 0.5 * (freq_range[0] + freq_range[1]) - 1e-9  # why the slack: (0.8 + 1.6) / 2 > 1.2 in floats
    out = {}
    for name, band in (("low", keep & ~high), ("high", keep & high)):
        if band.any():
            out[name] = float(np.sum(v[band]) / np.sum(v_cmd[band]))
    return out


# ------------------------------------------------------------------ power accounting
#: Actions above this frequency (Hz) count as jitter: the policy runs at 50 Hz (Nyquist
#: 25 Hz) and the fastest gait steps at 3.2 Hz, so 10 Hz leaves its first two harmonics
#: below the cut.
JITTER_CUTOFF_HZ = 10.0


def joint_power_terms(joint_vel: np.ndarray, torque: np.ndarray, damping=0.0, frictionloss=0.0, pd_kd=0.0) -> dict:
    """Instantaneous joint power terms (W) from joint velocities and motor torques (..., 12).

    Returns, each (...,) summed over the joints: ``abs`` sum_j |q_dot_j tau_j| (the CoT's
    numerator, eq. 15), ``positive`` (motor work done on the legs), ``negative`` (work the
    legs do on the motors, <= 0), ``damping`` (dissipated in passive joint damping,
    d q_dot^2), ``friction`` (dissipated in joint friction loss, f |q_dot|) and
    ``pd_damping`` (what the PD law's own derivative term -kd q_dot takes out, kd q_dot^2:
    part of the motor torque, so part of ``abs``; exact while the torque is not clipped);
    ``net_abs`` |sum_j q_dot_j tau_j| (eq. 24 as printed: one joint's negative work offsets
    another's positive work at the same instant); ``leg_net`` sum over legs of |the leg's
    summed joint power| (the joints laid out leg by leg, robot.JOINTS_PER_LEG each), so
    ``abs - leg_net`` is the power a leg's joints spend against each other and
    ``leg_net - net_abs`` what one leg spends against another; and ``per_joint`` (..., 12)
    |q_dot_j tau_j|.
    ``damping``, ``frictionloss`` and ``pd_kd`` (N m s/rad, N m, N m s/rad) broadcast against
    (...,), so a batch may carry per-environment values.
    """
    qd = np.asarray(joint_vel, float)
    p = qd * np.asarray(torque, float)
    return {
        "abs": np.sum(np.abs(p), axis=-1),
        "positive": np.sum(np.maximum(p, 0.0), axis=-1),
        "negative": np.sum(np.minimum(p, 0.0), axis=-1),
        "damping": np.asarray(damping) * np.sum(qd * qd, axis=-1),
        "friction": np.asarray(frictionloss) * np.sum(np.abs(qd), axis=-1),
        "pd_damping": np.asarray(pd_kd) * np.sum(qd * qd, axis=-1),
        "net_abs": np.abs(np.sum(p, axis=-1)),
        "leg_net": np.sum(np.abs(np.sum(p.reshape(p.shape[:-1] + (-1, len(JOINTS_PER_LEG))), axis=-1)), axis=-1),
        "per_joint": np.abs(p),
    }


def action_jitter(actions: np.ndarray, control_dt: float, cutoff_hz: float = JITTER_CUTOFF_HZ) -> float:
    """High-frequency share of the actions: the part of their variance (summed over joints)
    above ``cutoff_hz``, in [0, 1]. actions (T, 12) at period control_dt (s); nan if T < 4."""
    a = np.asarray(actions, float)
    if a.shape[0] < 4:
        return float("nan")
    spec = np.abs(np.fft.rfft(a - a.mean(axis=0), axis=0)) ** 2
    freq = np.fft.rfftfreq(a.shape[0], control_dt)
    total = float(spec[1:].sum())
    return float(spec[freq > cutoff_hz].sum() / total) if total > 0 else 0.0


def rotor_power(joint_vel: np.ndarray, joint_acc: np.ndarray, torque: np.ndarray, armature) -> dict:
    """What the rotors' inertia (the joint armature, kg m^2) takes of the joint power, (...,) each (W).

    joint_vel (rad/s), joint_acc (rad/s^2), torque (N m), all (..., 12). ``rotor`` is
    sum_j armature |q_ddot_j q_dot_j|: the kinetic energy the motor puts into its own rotor and
    takes back each time the joint speeds up and slows down (part of ``abs``: the motor torque
    includes armature q_ddot). ``abs_link`` is sum_j |q_dot_j (tau_j - armature q_ddot_j)|: the
    summed absolute power that the same motion would cost with massless rotors.
    """
    qd = np.asarray(joint_vel, float)
    inertial = np.asarray(armature) * np.asarray(joint_acc, float)
    return {"rotor": np.sum(np.abs(inertial * qd), axis=-1),
            "abs_link": np.sum(np.abs(qd * (np.asarray(torque, float) - inertial)), axis=-1)}


def power_shares(mean: dict) -> dict:
    """Shares of ``mean["abs"]`` (in [0, 1], rounded to 4 places) from mean powers (W) keyed as
    joint_power_terms: ``damping_share``, ``friction_share``, ``pd_damping_share``, and
    ``within_leg_share`` / ``across_leg_share`` (what a leg's joints, and one leg against
    another, spend against each other at the same instant). All 0 when ``abs`` is 0."""
    total = float(mean["abs"])
    share = lambda x: round(float(x) / total, 4) if total > 0 else 0.0  # noqa: E731
    return {
        "damping_share": share(mean["damping"]),
        "friction_share": share(mean["friction"]),
        "pd_damping_share": share(mean["pd_damping"]),
        "within_leg_share": share(mean["abs"] - mean["leg_net"]),
        "across_leg_share": share(mean["leg_net"] - mean["net_abs"]),
    }


def power_breakdown(joint_vel: np.ndarray, torque: np.ndarray, mass: float, speed: np.ndarray,
                    damping: float = 0.0, frictionloss: float = 0.0, pd_kd: float = 0.0,
                    actions: np.ndarray | None = None,
                    control_dt: float = 0.02, joint_names: tuple[str, ...] | None = None,
                    joint_acc: np.ndarray | None = None, armature: float = 0.0) -> dict:
    """Where the joint power of a segment goes, JSON-ready.

    joint_vel, torque (T, 12) samples (rad/s, N m) at any fixed rate; speed (T,) forward
    speed (m/s); mass (kg); actions (K, 12) at ``control_dt`` (s) for the jitter share.
    Mean powers in W: ``abs`` (sum |q_dot tau|), ``positive``, ``negative``, ``damping``,
    ``friction``, ``pd_damping`` (with the PD's kd, ``pd_kd``); their shares of ``abs``;
    ``cot`` (eq. 15 over the segment, mean_cot) and
    ``cot_positive`` (positive work only), ``cot_net`` (eq. 24's |q_dot^T tau|, ``net_abs``;
    for comparison only: the project's CoT is ``cot``); ``leg_net`` (W) and
    ``within_leg_share`` / ``across_leg_share``: the shares of ``abs`` that a leg's joints
    spend against each other and one leg against another at the same instant (what eq. 24's
    |q_dot^T tau| cancels); ``per_joint`` {name: mean |q_dot tau|};
    ``jitter`` (action_jitter, nan without actions). With ``joint_acc`` (T, 12) rad/s^2 and the
    ``armature`` (kg m^2), also rotor_power's ``rotor_w``, its ``rotor_share`` of ``abs`` and
    ``abs_link_w``.
    """
    terms = joint_power_terms(joint_vel, torque, damping, frictionloss, pd_kd)
    keys = ("abs", "positive", "negative", "damping", "friction", "pd_damping", "net_abs", "leg_net")
    mean = {k: float(np.mean(terms[k])) for k in keys}
    names = joint_names or tuple(f"j{i}" for i in range(terms["per_joint"].shape[-1]))
    per_joint = np.mean(terms["per_joint"].reshape(-1, len(names)), axis=0)
    return {
        **{f"{k}_w": round(v, 3) for k, v in mean.items()},
        **power_shares(mean),
        "cot": round(mean_cot(terms["abs"], mass, speed), 4),
        "cot_positive": round(mean_cot(terms["positive"], mass, speed), 4),
        "cot_net": round(mean_cot(terms["net_abs"], mass, speed), 4),
        "per_joint_w": {n: round(float(v), 3) for n, v in zip(names, per_joint, strict=True)},
        "jitter": round(action_jitter(actions, control_dt), 4) if actions is not None else float("nan"),
        **(_rotor_terms(joint_vel, joint_acc, torque, armature, mean["abs"]) if joint_acc is not None else {}),
    }


def _rotor_terms(joint_vel, joint_acc, torque, armature: float, abs_w: float) -> dict:
    rotor = {k: float(np.mean(v)) for k, v in rotor_power(joint_vel, joint_acc, torque, armature).items()}
    return {"rotor_w": round(rotor["rotor"], 3), "rotor_share": round(rotor["rotor"] / abs_w, 4) if abs_w > 0 else 0.0,
            "abs_link_w": round(rotor["abs_link"], 3)}


#: Window (s) over which stride_breakdown smooths the trunk's energies before differentiating:
#: long enough to average out a foot's contact impulse, short against a 3.2 Hz stride.
TRUNK_ENERGY_WINDOW_S = 0.01


#: d(leg axis angle)/d(knee angle): the hip-to-foot line of a thigh and calf of equal length
#: bisects the knee, so it turns by half the knee's angle (stride_breakdown's leg-axis split).
LEG_AXIS_KNEE_RATE = 0.5
assert THIGH_LENGTH == CALF_LENGTH, "the leg-axis split assumes a thigh and calf of equal length"


def stride_breakdown(joint_vel: np.ndarray, torque: np.ndarray, contact: np.ndarray, mass: float,
                     height: np.ndarray, speed: np.ndarray, dt: float, legs: tuple[str, ...] = LEGS) -> dict:
    """Where in the stride the joint power goes, JSON-ready.

    joint_vel, torque (T, 12) leg by leg (rad/s, N m); contact (T, 4) True while a foot is on
    the ground; height (T,) trunk z (m); speed (T,) forward speed (m/s); dt (s) sample period;
    mass (kg). Mean powers in W: ``per_leg_w`` {leg: sum |q_dot tau| of its joints};
    ``stance_w`` / ``swing_w`` the legs' sum |q_dot tau| while on / off the ground, and
    ``stance_within_leg_w`` / ``swing_within_leg_w`` the part a leg's joints spend against each
    other there (sum |q_dot tau| - |sum q_dot tau| per leg); ``trunk_vertical_w`` and
    ``trunk_forward_w``: mean |d/dt| of the trunk's vertical energy (m g z + m z_dot^2 / 2) and
    forward kinetic energy (m v^2 / 2), the energy the legs put in and take back each stride
    (the whole mass counted as the trunk's); ``stance_share`` the feet's time on the ground.
    ``stance_leg_length_w`` / ``stance_leg_rotation_w``: the stance legs' sagittal (thigh and
    calf) power in leg-axis coordinates, |(tau_calf - tau_thigh / 2) q_dot_calf| changing the
    hip-to-foot distance (the leg pushing or giving along its length, like a spring) and
    |tau_thigh (q_dot_thigh + q_dot_calf / 2)| turning the hip-to-foot line about the hip; their
    sum is the thigh and calf's power written in those coordinates (LEG_AXIS_KNEE_RATE).
    """
    qd3 = np.asarray(joint_vel, float).reshape(len(joint_vel), len(legs), -1)  # (T, 4, joints per leg)
    tau3 = np.asarray(torque, float).reshape(qd3.shape)
    p = qd3 * tau3
    on = np.asarray(contact, bool)
    leg_abs = np.abs(p).sum(axis=2)  # (T, 4)
    leg_within = leg_abs - np.abs(p.sum(axis=2))
    z = np.asarray(height, float)
    v = np.asarray(speed, float)
    z_dot = np.gradient(z, dt)
    w = max(int(round(TRUNK_ENERGY_WINDOW_S / dt)), 1)

    def swing_of(energy: np.ndarray) -> float:
        smooth = np.convolve(energy, np.ones(w) / w, mode="valid")
        return float(np.mean(np.abs(np.gradient(smooth, dt)))) if len(smooth) > 2 else float("nan")

    thigh, calf = JOINTS_PER_LEG.index("thigh"), JOINTS_PER_LEG.index("calf")
    leg_length = np.abs((tau3[..., calf] - LEG_AXIS_KNEE_RATE * tau3[..., thigh]) * qd3[..., calf])
    leg_rotation = np.abs(tau3[..., thigh] * (qd3[..., thigh] + LEG_AXIS_KNEE_RATE * qd3[..., calf]))
    r = lambda x: round(float(x), 3)  # noqa: E731
    return {
        "per_leg_w": {leg: r(x) for leg, x in zip(legs, leg_abs.mean(axis=0), strict=True)},
        "stance_w": r(np.mean(np.sum(leg_abs * on, axis=1))),
        "swing_w": r(np.mean(np.sum(leg_abs * ~on, axis=1))),
        "stance_within_leg_w": r(np.mean(np.sum(leg_within * on, axis=1))),
        "swing_within_leg_w": r(np.mean(np.sum(leg_within * ~on, axis=1))),
        "trunk_vertical_w": r(swing_of(mass * GRAVITY * z + 0.5 * mass * z_dot**2)),
        "trunk_forward_w": r(swing_of(0.5 * mass * v**2)),
        "stance_leg_length_w": r(np.mean(np.sum(leg_length * on, axis=1))),
        "stance_leg_rotation_w": r(np.mean(np.sum(leg_rotation * on, axis=1))),
        "stance_share": round(float(np.mean(on)), 4),
    }
