"""Where the joint power goes: one policy, gait frequency and speed on the ROS-free 1 kHz core.

Runs the policy with multigait_control.core.policy_runner.PolicyRunner on
multigait_sim.core.Simulator (the sim node's physics at 1 ms, no ROS), commanding
``speed`` from standstill (a step, or a ramp over ``--ramp`` s), lets it settle for
``--settle`` s, and prints metrics.power_breakdown over the next ``--duration`` s: mean
summed |q_dot tau|, positive and negative work, what the passive joint damping and
friction loss take, per-joint powers, CoT, CoT of positive work only and the action
jitter; plus the step response (time to 90 % of the command).

    python -m multigait_control.evaluation.power trot --frequency 2.4 --speed 1.0
    python -m multigait_control.evaluation.power gallop --frequency 3.2 --speed 1.5 --damping 1.0 --frictionloss 0.2

The joint dynamics default to the ones the policy was trained on (its metadata); any of
``--damping``, ``--frictionloss``, ``--armature`` switches to the paper's model
(multigait_sim.dynamics defaults) with those values changed.
"""

from __future__ import annotations

import argparse
import json

import mujoco
import numpy as np

from multigait_control.core import falls, gait_fidelity, metrics
from multigait_control.core.paths import policy_file
from multigait_control.core.policy_file import PolicyConfig, load_policy, trained_joint_dynamics, trained_target_margin
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.evaluation.rollout import Rollout
from multigait_msgs_py import robot
from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import GAITS
from multigait_sim.core import SimConfig, Simulator
from multigait_sim.dynamics import JointDynamics
from multigait_sim.pd import PDConfig


def run_policy(policy, gait: str, frequency: float, speed: float, seconds: float, joint: JointDynamics,
               ramp: float = 0.0, seed: int = 0) -> dict:
    """Run ``policy`` (a LoadedPolicy) on the 1 kHz Simulator for ``seconds`` s of sim time.

    The command is 0 at t = 0 and reaches ``speed`` (m/s) after ``ramp`` s (0: a step).
    Returns per physics step (1 ms) ``t`` (s), ``q`` (T, 12) rad, ``qd`` (T, 12), ``tau``
    (T, 12), ``v`` (T,) body-frame forward speed, ``height`` (T,) trunk z, ``tilt`` (T,) rad,
    ``contact`` (T, 4) feet on the ground, ``foot_force`` (T, 4) N their normal forces,
    ``off_foot_force`` (T, 9) N the ground's on thighs, calves and trunk (robot.OFF_FOOT_TOUCH_SENSORS),
    ``pitch`` (T,) rad (nose down positive, MuJoCo's y axis), ``foot`` (T, 4, 3) m in the
    heading frame (core.gait_fidelity.heading_frame);
    per policy tick (20 ms) ``actions`` (K, 12), ``command`` (K,), ``swing`` (K, 4) bool, the
    schedule's swing indicator (eq. 19), and ``clock`` (K,) the gait clock in [0, 1) (the
    phase generator's, before the leg offsets) that the tick's phase was computed from;
    ``steps_per_control`` (physics steps per tick: sample i belongs to tick i //
    steps_per_control); ``mass`` (kg); ``fell`` (bool). ``qd`` in rad/s, ``tau`` in N m.
    """
    sim = Simulator(SimConfig(seed=seed, joint=joint))
    # The policy itself at every command: the stack's stand at a zero command (stand_after_s) is off.
    runner = PolicyRunner({gait: policy}, PolicyConfig(stand_after_s=0.0))
    loop = Rollout(sim, runner)
    cmd = GaitCommand.for_gait(gait, frequency)
    n_ticks = int(round(seconds / sim.config.control_period))
    out = {k: [] for k in ("t", "q", "qd", "tau", "v", "height", "tilt", "pitch", "contact", "foot_force",
                           "off_foot_force", "foot", "base", "yaw")}
    actions, commands, swing, clock = [], [], [], []
    fell = False
    for k in range(n_ticks):
        t = k * sim.config.control_period
        v_cmd = speed if ramp <= 0 else speed * min(t / ramp, 1.0)
        clock.append(float(runner.phase.clock[0, 0]) if runner.phase is not None else 0.0)
        res = loop.tick(np.array([v_cmd, 0.0, 0.0]), cmd)
        actions.append(res.action)
        commands.append(v_cmd)
        swing.append(np.asarray(res.swing, float).reshape(-1) > 0.5)
        for r in loop.physics():
            up = np.empty(9)
            mujoco.mju_quat2Mat(up, r.base_quat)
            tilt = float(np.arccos(np.clip(up[8], -1.0, 1.0)))
            # Rotation matrix rows: up[6] is -sin(pitch) for a z-y-x (yaw, pitch, roll) trunk.
            pitch = float(np.arcsin(np.clip(-up[6], -1.0, 1.0)))
            for key, val in (("t", r.time), ("q", r.q), ("qd", r.qd), ("tau", r.tau), ("v", r.lin_vel_b[0]),
                             ("height", r.base_pos[2]), ("tilt", tilt), ("pitch", pitch), ("contact", r.contact),
                             ("foot_force", r.foot_force), ("off_foot_force", r.off_foot_force),
                             ("foot", sim.foot_positions()), ("base", r.base_pos), ("yaw", np.arctan2(up[3], up[0]))):
                out[key].append(val)
            fell |= bool(falls.fell(-up[8], r.base_pos[2]))  # training's rule, at once
    res = {k: np.asarray(v) for k, v in out.items()}
    # World foot positions to the heading frame in one pass, not per physics step.
    res["foot"] = gait_fidelity.heading_frame(res["foot"], res.pop("base"), res.pop("yaw"))
    res.update(actions=np.asarray(actions), command=np.asarray(commands), swing=np.asarray(swing),
               clock=np.asarray(clock),
               steps_per_control=sim.steps_per_control, mass=sim.mass, fell=bool(fell))
    return res


def rise_time(t: np.ndarray, v: np.ndarray, target: float, share: float = 0.9, window: float = 0.5) -> float:
    """First time (s) after which the speed averaged over ``window`` s reaches ``share`` of
    ``target`` (m/s); inf if it never does. The window spans a stride, so the intra-stride
    speed swing does not count as reaching it."""
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    w = max(int(round(window / dt)), 1)
    if len(v) < w:
        return float("inf")
    avg = np.convolve(v, np.ones(w) / w, mode="valid")  # avg[i] = mean of v[i : i + w]
    hit = np.flatnonzero(avg >= share * target)
    return float(t[hit[0] + w - 1]) if len(hit) else float("inf")


#: Bins of the stride-averaged profile (``phase_profile``): 5 % of a stride each.
PROFILE_BINS = 20


def breakdown(gait: str, frequency: float, speed: float, policy_path: str = "", joint: JointDynamics | None = None,
              settle: float = 3.0, duration: float = 10.0, ramp: float = 0.0, seed: int = 0) -> dict:
    """metrics.power_breakdown of one run after ``settle`` s, with the step response; JSON-ready.
    ``joint`` None: the dynamics the policy was trained on (core.policy_file.trained_joint_dynamics).
    Also ``stride`` (metrics.stride_breakdown), ``schedule`` (core.gait_fidelity.leg_schedule: per
    leg, (4,) lists), ``geometry`` (core.gait_fidelity.stride_geometry: per leg, (4,) lists),
    ``phase_profile`` (core.gait_fidelity.phase_profile over the gait clock of contact,
    scheduled contact, trunk height (m), vertical speed (m/s) and pitch (rad), forward speed
    (m/s), foot z (m, from the trunk origin), the feet's normal forces (N) and the ground's on
    the thighs FR, FL, RR, RL and the trunk (N: the knees on the ground)), ``support``
    (per leg, (4,) lists: mean and peak normal force, N, and the share of the robot's weight
    the leg's foot carries over the run; ``off_foot_weight_share``, a dict over
    robot.OFF_FOOT_TOUCH_SENSORS of the weight the ground carries on thighs, calves and trunk;
    ``body_contact_share``, the share of samples with a thigh or the trunk on the ground,
    robot.FALL_GEOMS), ``joint_limit_share`` (per joint name, share of samples near a limit),
    ``target_beyond_range`` (core.gait_fidelity.target_beyond_range of the targets the policy
    asked for, per joint name: share of ticks past the joint range and the farthest, rad) and
    ``target_margin`` (rad, how far past the range the runner let them go: the policy's)."""
    policy = load_policy(policy_path or policy_file(gait), gait=gait)
    joint = joint or trained_joint_dynamics(policy.metadata)
    run = run_policy(policy, gait, frequency, speed, settle + duration, joint, ramp, seed)
    period = SimConfig().control_period
    k0 = int(round(settle / period))
    # By index, not by time: the summed sim time is not exactly k0 * 20 ms at the tick boundary.
    keep = np.arange(len(run["t"])) >= k0 * run["steps_per_control"]
    dt = float(run["t"][1] - run["t"][0])
    # The acceleration over the physics step that ends at each sample: MuJoCo's velocity update.
    qdd = np.diff(run["qd"], axis=0, prepend=run["qd"][:1]) / dt
    out = metrics.power_breakdown(run["qd"][keep], run["tau"][keep], run["mass"], run["v"][keep],
                                  joint.damping, joint.frictionloss, PDConfig().kd, run["actions"][k0:], period,
                                  robot.JOINT_NAMES, joint_acc=qdd[keep], armature=joint.armature)
    out["stride"] = metrics.stride_breakdown(run["qd"][keep], run["tau"][keep], run["contact"][keep], run["mass"],
                                             run["height"][keep], run["v"][keep], dt)
    swing = np.repeat(run["swing"], run["steps_per_control"], axis=0)
    out["schedule"] = gait_fidelity.leg_schedule(run["contact"][keep], swing[keep], dt, frequency)
    out["geometry"] = gait_fidelity.stride_geometry(run["foot"][keep], run["contact"][keep], dt)
    # Each physics sample's gait clock: its tick's, advanced by the time into the tick.
    clock = np.repeat(run["clock"], run["steps_per_control"])
    clock = clock + (np.arange(len(clock)) % run["steps_per_control"] + 1) * dt * frequency
    vz = np.gradient(run["height"], dt)
    out["phase_profile"] = gait_fidelity.phase_profile(clock[keep], {
        "contact": run["contact"][keep], "scheduled_contact": ~swing[keep], "height": run["height"][keep],
        "vertical_speed": vz[keep], "pitch": run["pitch"][keep], "speed": run["v"][keep],
        "foot_z": run["foot"][keep][..., 2], "foot_force": run["foot_force"][keep],
        "body_force": run["off_foot_force"][keep][:, list(robot.FALL_TOUCH_INDEX)]},
        bins=PROFILE_BINS)
    force = run["foot_force"][keep]
    out["support"] = {"mean_force_n": np.round(force.mean(axis=0), 2).tolist(),
                      "peak_force_n": np.round(force.max(axis=0), 1).tolist(),
                      "weight_share": np.round(force.mean(axis=0) / (run["mass"] * 9.81), 4).tolist()}
    off = run["off_foot_force"][keep]
    out["support"]["off_foot_weight_share"] = dict(zip(
        robot.OFF_FOOT_TOUCH_SENSORS, np.round(off.mean(axis=0) / (run["mass"] * 9.81), 4).tolist(), strict=True))
    out["support"]["body_contact_share"] = round(float(np.mean(
        np.any(off[:, list(robot.FALL_TOUCH_INDEX)] > robot.CONTACT_FORCE_N, axis=1))), 4)
    out["joint_limit_share"] = dict(zip(robot.JOINT_NAMES, np.round(gait_fidelity.joint_limit_share(
        run["q"][keep], robot.JOINT_LOWER, robot.JOINT_UPPER), 4).tolist(), strict=True))
    # The recorded actions are the runner's, clipped as in training; the margin clip comes after.
    asked = robot.DEFAULT_JOINT_POS + PDConfig().action_scale * run["actions"][k0:]
    beyond = gait_fidelity.target_beyond_range(asked, robot.JOINT_LOWER, robot.JOINT_UPPER)
    out["target_beyond_range"] = {key: dict(zip(robot.JOINT_NAMES, np.round(val, 4).tolist(), strict=True))
                                  for key, val in beyond.items()}
    out["target_margin"] = trained_target_margin(policy.metadata)
    return {"gait": gait, "frequency": frequency, "speed": speed, "joint": joint.to_metadata(),
            "mean_speed": round(float(np.mean(run["v"][keep])), 4),
            "tracking_rmse": round(metrics.tracking_rmse(run["v"][keep], speed), 4),
            "rise_time_90_s": round(rise_time(run["t"], run["v"], speed), 3) if ramp <= 0 else None,
            "fell": run["fell"], **out}


def format_breakdown(b: dict) -> str:
    lines = [f"{b['gait']} {b['frequency']} Hz at {b['speed']} m/s: mean speed {b['mean_speed']:.3f} m/s, "
             f"RMSE {b['tracking_rmse']:.3f}, fell {b['fell']}, 90 % rise {b['rise_time_90_s']} s",
             f"  sum |q_dot tau| {b['abs_w']:8.2f} W   CoT {b['cot']:.3f}   "
             f"(positive work only: CoT {b['cot_positive']:.3f}; eq. 24's |q_dot^T tau|: {b['cot_net']:.3f})",
             f"  positive work   {b['positive_w']:8.2f} W   negative {b['negative_w']:.2f} W",
             f"  passive damping {b['damping_w']:8.2f} W   ({100 * b['damping_share']:.1f} %)",
             f"  friction loss   {b['friction_w']:8.2f} W   ({100 * b['friction_share']:.1f} %)",
             f"  PD's kd q_dot^2 {b['pd_damping_w']:8.2f} W   ({100 * b['pd_damping_share']:.1f} % of the motor power: "
             "the PD law's own damping)",
             f"  legs' joints against each other {b['abs_w'] - b['leg_net_w']:8.2f} W "
             f"({100 * b['within_leg_share']:.1f} %), one leg against another "
             f"({100 * b['across_leg_share']:.1f} %): what eq. 24 cancels",
             f"  rotor inertia   {b['rotor_w']:8.2f} W   ({100 * b['rotor_share']:.1f} %: armature "
             f"{b['joint']['armature']:g} kg m^2 sped up and slowed; with massless rotors {b['abs_link_w']:.2f} W)",
             f"  action jitter (share above {metrics.JITTER_CUTOFF_HZ:g} Hz) {b['jitter']:.3f}",
             "  per joint (W): " + ", ".join(f"{n.removesuffix('_joint')} {w:.1f}"
                                             for n, w in b["per_joint_w"].items())]
    st = b.get("stride")
    if st:
        lines += ["  per leg (W): " + ", ".join(f"{leg} {w:.1f}" for leg, w in st["per_leg_w"].items()),
                  f"  feet on the ground {st['stance_w']:.1f} W (joints against each other "
                  f"{st['stance_within_leg_w']:.1f}), in the air {st['swing_w']:.1f} W "
                  f"({st['swing_within_leg_w']:.1f}); stance share {st['stance_share']:.2f}",
                  f"  stance legs' thigh and calf along the leg axis: changing its length "
                  f"{st['stance_leg_length_w']:.1f} W, turning it about the hip {st['stance_leg_rotation_w']:.1f} W",
                  f"  trunk energy in and out: vertical {st['trunk_vertical_w']:.1f} W, "
                  f"forward {st['trunk_forward_w']:.1f} W"]
    sc = b.get("schedule")
    if sc:
        lines.append("  per leg, against the contact schedule (" + ", ".join(robot.LEGS) + "):")
        for key, label in (("contact_error", "contact error"), ("ground_share", "on the ground"),
                           ("scheduled_ground_share", "scheduled on the ground"),
                           ("touchdowns_per_stride", "landings per stride"),
                           ("touchdown_lag", "landing lag (periods, - early)")):
            lines.append(f"    {label:31s} " + " ".join(
                "     -" if x is None else f"{x:+6.2f}" if key == "touchdown_lag" else f"{x:6.2f}" for x in sc[key]))
    g = b.get("geometry")
    if g:
        lines.append("  per leg, where the feet go (heading frame, from the trunk origin; m, s):")
        for key, label in (("touchdown_x", "x at landing"), ("liftoff_x", "x at lift-off"),
                           ("stance_sweep", "stance sweep"), ("stance_s", "stance time"),
                           ("swing_s", "swing time"), ("swing_reach", "swing reach"),
                           ("swing_height", "swing height")):
            lines.append(f"    {label:31s} " + " ".join("     -" if x is None else f"{x:+6.3f}" for x in g[key]))
    sup = b.get("support")
    if sup:
        lines.append("  per leg, what it carries: mean normal force (N) "
                     + " ".join(f"{x:6.1f}" for x in sup["mean_force_n"]) + ", share of the weight "
                     + " ".join(f"{x:.2f}" for x in sup["weight_share"]) + ", peak (N) "
                     + " ".join(f"{x:.0f}" for x in sup["peak_force_n"]))
        if "off_foot_weight_share" in sup:
            on = {k.removesuffix("_touch"): x for k, x in sup["off_foot_weight_share"].items() if x >= 0.005}
            lines.append(f"  off the feet: a thigh or the trunk on the ground {100 * sup['body_contact_share']:.0f} % "
                         "of the time; share of the weight carried there: "
                         + (", ".join(f"{k} {x:.2f}" for k, x in on.items()) or "none"))
    near = {n.removesuffix("_joint"): s for n, s in b.get("joint_limit_share", {}).items() if s > 0}
    if near:
        lines.append(f"  time within {gait_fidelity.LIMIT_MARGIN:g} rad of a joint limit: "
                     + ", ".join(f"{n} {100 * s:.0f} %" for n, s in near.items()))
    tb = b.get("target_beyond_range")
    if tb:
        past = {n.removesuffix("_joint"): (s, tb["max_rad"][n]) for n, s in tb["share"].items() if s > 0}
        lines.append(f"  targets asked past the joint range (the runner clips at {b['target_margin']:g} rad past it): "
                     + (", ".join(f"{n} {100 * s:.0f} % of ticks, up to {m:.2f} rad" for n, (s, m) in past.items())
                        or "none"))
    return "\n".join(lines)


def format_profile(b: dict) -> str:
    """The stride-averaged profile as a table: per bin the measured and scheduled contacts
    (legs in robot.LEGS order, '#' down, '.' up, by majority), trunk height (cm), its
    vertical speed (m/s), pitch (deg), forward speed (m/s), each foot's normal force (N) and
    the ground's on the thighs and the trunk (N)."""
    p = b["phase_profile"]
    lines = ["  phase  contact  scheduled  height(cm)  vz(m/s)  pitch(deg)  speed   force FR/FL/RR/RL (N)"
             + ("   thighs FR/FL/RR/RL, trunk (N)" if "body_force" in p else "")]
    for i, ph in enumerate(p["phase"]):
        if p["contact"][i] is None:
            continue
        feet = "".join("#" if c >= 0.5 else "." for c in p["contact"][i])
        plan = "".join("#" if c >= 0.5 else "." for c in p["scheduled_contact"][i])
        line = f"  {ph:5.3f}  {feet:>7s}  {plan:>9s}  {100 * p['height'][i]:10.1f}  "
        # Profiles written before these keys existed print without them.
        line += f"{p['vertical_speed'][i]:+7.2f}  " if "vertical_speed" in p else "         "
        line += f"{np.degrees(p['pitch'][i]):10.1f}  {p['speed'][i]:5.2f}"
        if "foot_force" in p:
            line += "   " + " ".join(f"{f:5.0f}" for f in p["foot_force"][i])
        if "body_force" in p:
            line += "   " + " ".join(f"{f:5.0f}" for f in p["body_force"][i])
        lines.append(line)
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=sorted(GAITS))
    ap.add_argument("--frequency", type=float, required=True, help="gait frequency (Hz)")
    ap.add_argument("--speed", type=float, required=True, help="forward command (m/s)")
    ap.add_argument("--policy", default="", help="policy file (default policies/<gait>.pt)")
    ap.add_argument("--settle", type=float, default=3.0, help="seconds before the measurement")
    ap.add_argument("--duration", type=float, default=10.0, help="seconds measured")
    ap.add_argument("--ramp", type=float, default=0.0, help="ramp the command in over this many s (0: a step)")
    ap.add_argument("--damping", type=float, help="joint damping (N m s/rad); default: the policy's trained model")
    ap.add_argument("--frictionloss", type=float, help="joint friction loss (N m); default: as --damping")
    ap.add_argument("--armature", type=float, help="joint armature (kg m^2); default: as --damping")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--profile", action="store_true", help="also print the stride-averaged profile")
    ap.add_argument("--json", default="", help="also write the breakdown here")
    a = ap.parse_args(argv)
    joint = None
    if (a.damping, a.frictionloss, a.armature) != (None, None, None):
        d = JointDynamics()
        try:
            joint = JointDynamics(d.damping if a.damping is None else a.damping,
                                  d.frictionloss if a.frictionloss is None else a.frictionloss,
                                  d.armature if a.armature is None else a.armature)
        except ValueError as exc:
            ap.error(str(exc))
    b = breakdown(a.gait, a.frequency, a.speed, a.policy, joint, a.settle, a.duration, a.ramp, a.seed)
    print(format_breakdown(b))
    if a.profile:
        print(format_profile(b))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(b, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
