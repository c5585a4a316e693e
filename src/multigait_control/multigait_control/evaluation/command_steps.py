"""Falls under random command steps, on the ROS-free core (what the soak measures, without ROS).

    python -m multigait_control.evaluation.command_steps --minutes 10 --seed 0 --accel 1.0  # slewed, 1 m/s^2
    python -m multigait_control.evaluation.command_steps --minutes 10 --seed 0 --accel 0    # raw steps
    python -m multigait_control.evaluation.command_steps --minutes 2 --seed 1 --no-speed-guard  # Table 5 alone
    python -m multigait_control.evaluation.command_steps --step-ups --accel 0                # walk -> fast steps

The stack's loop in one process (evaluation.rollout): the Simulator at 1 kHz, the PolicyRunner
at 50 Hz with the committed policies, the FSM (Table 5) every 10 ticks, and the soak's seeded
random schedule (stack.soak.random_schedule: 0-2.5 m/s, the trained yaw range, held 2-10 s) on
sim time. The forward command goes through core.commands.CommandSlew at ``--accel`` m/s^2
before both the FSM and the policy, as in the nodes, and the FSM's switches down go by the
measured speed (core.selection.GuardedFsm on a SpeedWindow, as the selector node does on /odom)
unless ``--no-speed-guard``; ``--blend`` cross-fades the gait weights on each switch
(PolicyConfig.switch_blend_s). A fall (core.falls.FallCheck: tilt over 60 deg, or the trunk
under 0.15 m for 1 s) is logged with the gait and the commands around it, and the robot is
reset standing.
Prints the falls per minute; ``--json`` writes them. ``--step-ups`` replaces the random
schedule with step_up_schedule: 45 steps from a walk to a gallop's speed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys

import numpy as np

from multigait_control.core.commands import CommandLimits, CommandSlew
from multigait_control.core.falls import FallCheck, gravity_z
from multigait_control.core.paths import policy_dir
from multigait_control.core.policy_file import PolicyConfig, load_policy_dir, trained_joint_dynamics
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.core.selection import GuardedFsm, SpeedWindow, fsm_select
from multigait_control.evaluation.rollout import Rollout
from multigait_control.stack.soak import random_schedule, trained_yaw_range
from multigait_sim.core import SimConfig, Simulator

#: step_up_schedule's phases (s): walking before each step, and the step held
STEP_UP_WALK_S, STEP_UP_HOLD_S = 3.0, 4.0


def step_up_schedule() -> list[tuple[float, float, float]]:
    """[(start s, vx m/s, yaw rate rad/s)]: STEP_UP_WALK_S of walking at 0.05 / 0.2 / 0.35 m/s,
    then STEP_UP_HOLD_S stepped to 1.3 / 1.6 / 1.9 / 2.2 / 2.5 m/s with a yaw rate of -0.3 / 0 /
    0.3 rad/s, each combination once (45 steps, 315 s): the step Table 5 takes straight from walk
    to gallop. The run lasts until the last start plus STEP_UP_HOLD_S."""
    out, t = [], 0.0
    for v0, v1, wz in itertools.product((0.05, 0.2, 0.35), (1.3, 1.6, 1.9, 2.2, 2.5), (-0.3, 0.0, 0.3)):
        out += [(t, v0, 0.0), (t + STEP_UP_WALK_S, v1, wz)]
        t += STEP_UP_WALK_S + STEP_UP_HOLD_S
    return out


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 3)


def run(minutes: float, seed: int, accel: float, policies: str, guard: bool = True,
        schedule: list[tuple[float, float, float]] | None = None, blend_s: float = PolicyConfig.switch_blend_s) -> dict:
    """``minutes`` of sim time under ``schedule`` (default: the soak's random one for ``seed``)."""
    pols = load_policy_dir(policies)
    sim = Simulator(SimConfig(seed=seed, joint=trained_joint_dynamics(pols["trot"].metadata)))
    runner, slew = PolicyRunner(pols, PolicyConfig(switch_blend_s=blend_s)), CommandSlew(accel)
    loop = Rollout(sim, runner)
    sched = schedule if schedule is not None else random_schedule(minutes, seed, trained_yaw_range(policies))
    dt = sim.config.control_period
    falls, seg, fall_check, gait = [], 0, FallCheck(), fsm_select(0.0)
    speeds, switches, fsm = SpeedWindow(), [], GuardedFsm(guard)
    for k in range(int(round(minutes * 60.0 / dt))):
        t = k * dt
        while seg + 1 < len(sched) and sched[seg + 1][0] <= t:
            seg += 1
        command = slew.apply(np.array([sched[seg][1], 0.0, sched[seg][2]]), t)
        if k % 10 == 0:
            # the selector node sees /odom up to the previous control boundary (nodes/selector.py)
            measured = speeds.mean(t - dt)
            new = fsm.select(t, command[0], measured)
            if (new.active_gait, new.frequency) != (gait.active_gait, gait.frequency):
                switches.append({"t": round(t, 2), "from": gait.label, "to": new.label,
                                 "vx_applied": round(float(command[0]), 3), "vx_measured": _round(measured),
                                 "table5": fsm_select(command[0]).label})
            gait = new
        _, r = loop.step(command, gait)
        speeds.add(t + dt, r.lin_vel_b[0])
        if fall_check.update(t, r.base_pos[2], gravity_z(r.base_quat)):
            falls.append({"t": round(t, 2), "gait": gait.label,
                          "vx_cmd": round(sched[seg][1], 3), "vx_before": round(sched[seg - 1][1], 3) if seg else None,
                          "since_change_s": round(t - sched[seg][0], 2), "vx_applied": round(float(command[0]), 3),
                          "last_switch": switches[-1] if switches else None})
            loop.reset()
            slew.reset()
            speeds, fall_check = SpeedWindow(), FallCheck()
            fsm.reset()
    return {"minutes": minutes, "seed": seed, "accel": accel, "speed_guard": guard, "blend_s": blend_s,
            "commands": len(sched),
            "falls": len(falls), "falls_per_minute": len(falls) / minutes, "fall_log": falls, "switches": switches}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="sim time (min)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--accel", type=float, default=CommandLimits.accel, help="forward command slew (m/s^2; 0: steps)")
    ap.add_argument("--policy-dir", default=str(policy_dir()))
    ap.add_argument("--no-speed-guard", action="store_true", help="the FSM on the command alone (Table 5)")
    ap.add_argument("--step-ups", action="store_true",
                    help="step_up_schedule instead of the random one (--minutes ignored)")
    ap.add_argument("--blend", type=float, default=PolicyConfig.switch_blend_s,
                    help="the runner's switch_blend_s: cross-fade the gait weights on a switch (s; 0: at once)")
    ap.add_argument("--json", help="write the result here")
    a = ap.parse_args(argv)
    sched = step_up_schedule() if a.step_ups else None
    minutes = (sched[-1][0] + STEP_UP_HOLD_S) / 60.0 if sched else a.minutes
    res = run(minutes, a.seed, a.accel, a.policy_dir, guard=not a.no_speed_guard, schedule=sched, blend_s=a.blend)
    print(f"{res['minutes']:g} min, seed {res['seed']}, accel {res['accel']:g} m/s^2, speed guard "
          f"{'on' if res['speed_guard'] else 'off'}: {res['falls']} falls "
          f"({res['falls_per_minute']:.2f}/min) in {res['commands']} commands")
    for f in res["fall_log"]:
        print(f"  t {f['t']:7.2f} s  {f['gait']:14s} command {f['vx_before']} -> {f['vx_cmd']} m/s "
              f"{f['since_change_s']} s before (applied {f['vx_applied']})")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
