"""Standing still at a zero command, and walking off again: drift and restart on the 1 kHz core.

    python -m multigait_control.evaluation.standstill [--gait walk --frequency 0.8 --speed 0.3]

On the ROS-free core (Simulator at 1 kHz, PolicyRunner at 50 Hz, commands through CommandSlew
as the nodes pass them), three phases from a standing start:
1. ``hold_s`` s at a zero command: the drift, mean |v| (planar trunk speed, m/s) over it;
2. ``speed`` m/s for ``walk_s`` s, then the command back to zero (slewed): the drift over the
   ``hold_s`` s that follow the first ``settle_s`` s after the command reached zero;
3. ``speed`` m/s again: the restart time, from the new command to the first tick at which the
   forward speed averaged over 0.2 s reaches half the command.
Each phase is run with the runner's stand mode (PolicyConfig.stand_after_s) and without it,
so that the policy's own drift is measured beside the stack's.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace

import numpy as np

from multigait_control.core.commands import CommandSlew
from multigait_control.core.falls import FallCheck, gravity_z
from multigait_control.core.paths import policy_dir
from multigait_control.core.policy_file import PolicyConfig, load_policy_dir, trained_joint_dynamics
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.core.selection import fixed_select
from multigait_control.evaluation.rollout import Rollout
from multigait_sim.core import SimConfig, Simulator

#: Window (s) of the forward speed average that times the restart.
RESTART_WINDOW_S = 0.2


def run(policies: dict, gait: str, frequency: float, speed: float, config: PolicyConfig = PolicyConfig(),
        hold_s: float = 10.0, walk_s: float = 4.0, settle_s: float = 1.0, restart_s: float = 3.0,
        seed: int = 0) -> dict:
    """One standing start, hold, walk, stop, hold and restart; returns {"drift_start",
    "drift_after_walk" (mean planar speed, m/s), "restart_s" (s; None if it never reached half
    the command within ``restart_s``), "speed_walking" (m/s, mean forward speed over the last
    second of the walk), "fell" (bool), "standing_share" (share of the hold ticks the runner stood)}."""
    sim = Simulator(SimConfig(seed=seed, joint=trained_joint_dynamics(next(iter(policies.values())).metadata)))
    loop = Rollout(sim, PolicyRunner(policies, config))
    slew = CommandSlew(1.0)
    dt = loop.dt
    gait_cmd = fixed_select(gait, frequency)
    zero_from = hold_s + walk_s + speed / 1.0  # the slewed command reaches zero here
    hold2 = (zero_from + settle_s, zero_from + settle_s + hold_s)
    restart_at = hold2[1]
    end = restart_at + restart_s
    fall, fell = FallCheck(), False
    speeds, planar, forward_walk, stood = [], [], [], []
    restart = None
    window = int(round(RESTART_WINDOW_S / dt))
    for k in range(int(round(end / dt))):
        t = k * dt
        want = speed if hold_s <= t < hold_s + walk_s or t >= restart_at else 0.0
        res, r = loop.step(slew.apply(np.array([want, 0.0, 0.0]), t), gait_cmd)
        v = float(np.hypot(r.lin_vel_b[0], r.lin_vel_b[1]))
        planar.append((t, v))
        if hold_s + walk_s - 1.0 <= t < hold_s + walk_s:
            forward_walk.append(float(r.lin_vel_b[0]))
        if t < hold_s or hold2[0] <= t < hold2[1]:
            stood.append(res.standing)
        if t >= restart_at:
            speeds.append(float(r.lin_vel_b[0]))
            if restart is None and len(speeds) >= window and np.mean(speeds[-window:]) >= 0.5 * speed:
                restart = round(t + dt - restart_at, 3)
        if fall.update(t, r.base_pos[2], gravity_z(r.base_quat)):
            fell = True
            break

    def drift(lo: float, hi: float) -> float | None:
        vs = [v for t, v in planar if lo <= t < hi]
        return round(float(np.mean(vs)), 4) if vs else None

    return {"drift_start": drift(0.0, hold_s), "drift_after_walk": drift(*hold2), "restart_s": restart,
            "speed_walking": round(float(np.mean(forward_walk)), 3) if forward_walk else None, "fell": fell,
            "standing_share": round(float(np.mean(stood)), 3) if stood else None}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gait", default="walk")
    ap.add_argument("--frequency", type=float, default=0.8)
    ap.add_argument("--speed", type=float, default=0.3, help="the walking command (m/s)")
    ap.add_argument("--hold", type=float, default=10.0, help="s at a zero command, each time")
    ap.add_argument("--policy-dir", default=None)
    ap.add_argument("--json", help="write the result here")
    args = ap.parse_args(argv)
    pols = load_policy_dir(args.policy_dir or policy_dir())
    out = {"gait": args.gait, "frequency": args.frequency, "speed": args.speed, "hold_s": args.hold}
    for name, cfg in (("stand_mode", PolicyConfig()), ("policy_only", replace(PolicyConfig(), stand_after_s=0.0))):
        out[name] = run(pols, args.gait, args.frequency, args.speed, cfg, hold_s=args.hold)
        print(f"{args.gait} {args.frequency} Hz, {name}: {out[name]}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
