"""Gait handoffs at every point of a stride: does the new gait's policy take over a moving robot?

    python -m multigait_control.evaluation.handoff --speeds 0.22 0.3            # trot 1.2 Hz -> walk 0.8 Hz
    python -m multigait_control.evaluation.handoff --to-policy test/data/walk_knee_free.pt \\
        --speeds 0.3 --trace --json /tmp/handoff.json

On the ROS-free core (Simulator at 1 kHz, PolicyRunner at 50 Hz, as in the nodes): the robot
starts standing, runs the ``--from`` gait at ``--from-frequency`` under a constant forward
command (through CommandSlew at ``--accel``, as the nodes do), and at time T the gait command
switches to ``--to`` at ``--to-frequency`` (one-hot, as the FSM sends it; the runner keeps its
phase, observation history and last action, as the policy node does, and cross-fades the
weights over ``--blend`` s, PolicyConfig.switch_blend_s). T takes ``--points``
values spread over one stride of the first gait from ``--switch-at`` s, so every phase of the
stride is handed over once. A fall is the soak's (core.falls.FallCheck): tilt over 60 deg, or
the trunk under 0.15 m for 1 s; it is timed from the switch. ``--trace`` keeps, for each
handoff that fell, every control tick from the switch to the fall: trunk height (m), tilt
(deg), forward speed (m/s), the feet in contact and the body zones on the ground
(robot.OFF_FOOT_TOUCH_SENSORS).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from multigait_control.core.commands import CommandLimits, CommandSlew
from multigait_control.core.falls import FallCheck, gravity_z, tilt_deg
from multigait_control.core.paths import policy_dir
from multigait_control.core.policy_file import PolicyConfig, load_policy, load_policy_dir, trained_joint_dynamics
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.core.selection import fixed_select
from multigait_control.evaluation.rollout import Rollout
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.core import SimConfig, Simulator


def roll_pitch_deg(quat_wxyz) -> tuple[float, float]:
    """Roll (about x, left side up positive) and pitch (about y, nose down positive) in degrees."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    roll = np.degrees(np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0)))
    return float(roll), float(pitch)


def handoff(runner: PolicyRunner, sim: Simulator, speed: float, switch_t: float, gaits: tuple,
            after_s: float, accel: float, trace: bool) -> dict:
    """One handoff from standing: ``gaits`` = (from GaitCommand, to GaitCommand) at ``switch_t`` s.

    Returns {"switch_t", "fell_after_s" (s after the switch, None if it did not fall; -1 if the
    first gait fell before it), "mean_speed_after" (m/s over the ticks after the switch until a
    fall or the end), "joint_velocity_ratio" (section 4.2's safety figure: the largest joint
    speed, sampled at the control ticks, in the first second after the switch over that in the
    next one; None if it fell sooner), "target_jump_rad" and "target_jump_joint" (the largest
    change of a joint target at the switching tick, rad, and its joint),
    "target_step_before_rad" (the largest tick-to-tick target change over the stride before
    the switch, for scale), "trace" (per-tick dicts, only when ``trace`` and it fell)}.
    """
    loop = Rollout(sim, runner)
    loop.reset()
    slew = CommandSlew(accel)
    dt = loop.dt
    rows, speeds, fall_check, fell = [], [], FallCheck(), None
    target_prev, steps_before, jump, qd_after = None, [], None, []
    for k in range(int(round((switch_t + after_s) / dt))):
        t = k * dt
        after = t >= switch_t - 1e-9
        gait = gaits[1] if after else gaits[0]
        command = slew.apply(np.array([speed, 0.0, 0.0]), t)
        res, r = loop.step(command, gait)
        target = res.target
        if target_prev is not None:
            step = np.abs(target - target_prev)
            if not after:
                steps_before.append(float(step.max()))
            elif jump is None:
                jump = (float(step.max()), robot.JOINT_NAMES[int(step.argmax())])
        target_prev = target
        tilt = tilt_deg(*r.base_quat)
        if after:
            speeds.append(float(r.lin_vel_b[0]))
            qd_after.append(float(np.abs(r.qd).max()))
            if trace:
                roll, pitch = roll_pitch_deg(r.base_quat)
                rows.append({"t_after": round(t + dt - switch_t, 3), "height": round(float(r.base_pos[2]), 4),
                             "tilt_deg": round(tilt, 1), "roll_deg": round(roll, 1), "pitch_deg": round(pitch, 1),
                             "vx": round(float(r.lin_vel_b[0]), 3),
                             "feet": [leg for leg, c in zip(robot.LEGS, r.contact) if c],
                             "body": [s.removesuffix("_touch") for s, f in zip(robot.OFF_FOOT_TOUCH_SENSORS,
                                                                               r.off_foot_force)
                                      if f > robot.CONTACT_FORCE_N]})
        if fall_check.update(t, r.base_pos[2], gravity_z(r.base_quat)):
            if t >= switch_t - 1e-9:
                fell = round(t + dt - switch_t, 2)
            else:
                fell = -1.0  # before the switch: the first gait fell
            break
    # section 4.2's safety figure: max joint speed in the first second after the switch over
    # that in the next second (needs two seconds standing after the switch)
    n = int(round(1.0 / dt))
    ratio = max(qd_after[:n]) / max(qd_after[n:2 * n]) if len(qd_after) >= 2 * n else None
    stride_ticks = int(round(1.0 / (gaits[0].frequency * dt)))
    out = {"switch_t": round(switch_t, 3), "fell_after_s": fell,
           "mean_speed_after": round(float(np.mean(speeds)), 3) if speeds else None,
           "joint_velocity_ratio": round(ratio, 3) if ratio is not None else None,
           "target_jump_rad": round(jump[0], 3) if jump else None, "target_jump_joint": jump[1] if jump else None,
           "target_step_before_rad": round(max(steps_before[-stride_ticks:]), 3) if steps_before else None}
    if trace and fell is not None:
        out["trace"] = rows
    return out


def run(policies: dict, from_gait: str, from_hz: float, to_gait: str, to_hz: float, speeds: list[float],
        switch_at: float, points: int, after_s: float, accel: float, trace: bool, seed: int = 0,
        blend_s: float = PolicyConfig.switch_blend_s) -> dict:
    """Every handoff for every speed; the result as ``main`` writes it (JSON-ready)."""
    sim = Simulator(SimConfig(seed=seed, joint=trained_joint_dynamics(policies[to_gait].metadata)))
    runner = PolicyRunner(policies, PolicyConfig(switch_blend_s=blend_s))
    gaits = (fixed_select(from_gait, from_hz), fixed_select(to_gait, to_hz))
    stride = 1.0 / gaits[0].frequency
    times = [switch_at + stride * i / points for i in range(points)]
    res = {"from": gaits[0].label, "to": gaits[1].label, "accel": accel, "after_s": after_s, "seed": seed,
           "blend_s": blend_s,
           "policies": {g: str(p.path) for g, p in policies.items()}, "speeds": {}}
    for v in speeds:
        runs = [handoff(runner, sim, v, t, gaits, after_s, accel, trace) for t in times]
        falls = [r for r in runs if r["fell_after_s"] is not None]
        res["speeds"][f"{v:g}"] = {"handoffs": len(runs), "falls": len(falls), "runs": runs}
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="from_gait", default="trot", choices=GAIT_NAMES)
    ap.add_argument("--from-frequency", type=float, default=1.2, help="Hz")
    ap.add_argument("--to", dest="to_gait", default="walk", choices=GAIT_NAMES)
    ap.add_argument("--to-frequency", type=float, default=0.8, help="Hz")
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.22, 0.3], help="forward commands (m/s)")
    ap.add_argument("--switch-at", type=float, default=3.0, help="first switch time (s of sim time)")
    ap.add_argument("--points", type=int, default=11, help="switch times over one stride of the first gait")
    ap.add_argument("--after", type=float, default=6.0, help="sim time run after each switch (s)")
    ap.add_argument("--accel", type=float, default=CommandLimits.accel, help="forward command slew (m/s^2; 0: step)")
    ap.add_argument("--policy-dir", default=str(policy_dir()))
    ap.add_argument("--to-policy", default=None, help="the second gait's policy file instead of the folder's")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--blend", type=float, default=PolicyConfig.switch_blend_s,
                    help="the runner's switch_blend_s: cross-fade the gait weights over this long (s; 0: at once)")
    ap.add_argument("--trace", action="store_true", help="keep the ticks of each handoff that fell")
    ap.add_argument("--json", help="write the result here")
    a = ap.parse_args(argv)
    if a.points < 1 or a.after <= 0 or a.switch_at < 0 or not all(np.isfinite(a.speeds)):
        ap.error("--points >= 1, --after > 0, --switch-at >= 0 and finite --speeds, please")
    pols = load_policy_dir(a.policy_dir, gaits=tuple(dict.fromkeys((a.from_gait, a.to_gait))))
    if a.to_policy:
        pols[a.to_gait] = load_policy(a.to_policy, gait=a.to_gait)
    res = run(pols, a.from_gait, a.from_frequency, a.to_gait, a.to_frequency, a.speeds, a.switch_at, a.points,
              a.after, a.accel, a.trace, a.seed, a.blend)
    print(f"{res['from']} -> {res['to']} ({pols[a.to_gait].path}), slew {a.accel:g} m/s^2:")
    for v, s in res["speeds"].items():
        ratios = [r["joint_velocity_ratio"] for r in s["runs"] if r["joint_velocity_ratio"] is not None]
        jumps = [r["target_jump_rad"] for r in s["runs"] if r["target_jump_rad"] is not None]
        before = [r["target_step_before_rad"] for r in s["runs"] if r["target_step_before_rad"] is not None]
        print(f"  {v} m/s: {s['falls']} of {s['handoffs']} fell; s after the switch: "
              f"{[r['fell_after_s'] for r in s['runs']]}")
        if ratios and jumps and before:
            print(f"    joint velocity ratio median {np.median(ratios):.2f} (max {max(ratios):.2f}); target jump at "
                  f"the switch median {np.median(jumps):.3f} rad (max {max(jumps):.3f}), largest tick-to-tick "
                  f"step in the stride before {np.median(before):.3f} rad")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
