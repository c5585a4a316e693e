"""Sim-to-sim check: a gait policy through the real ROS stack against the batched evaluation.

The stack runs in lock-step (sim node at 1 kHz physics, policy node at 50 Hz, selector in
``fixed`` mode at the given frequency) with a constant forward command for ``duration`` s of
sim time from t = 0 (a lock-step profile, stamped, as the demo's). Pass: no fall (core.falls.fell:
trunk above 0.15 m, tilt under 60 deg, at every sample), and tracking RMSE within
``tolerance`` (0.05 m/s) of the batched evaluation (5 ms physics, noiseless command) at the
same command.

    python -m multigait_control.evaluation.sim2sim trot --speed 0.8 --frequency 2.4
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from multigait_control.core import falls, metrics
from multigait_control.core.paths import policy_file
from multigait_control.core.policy_file import load_policy, trained_joint_dynamics, trained_target_margin
from multigait_control.evaluation.feasibility import evaluate_commands
from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_sim.dynamics import JointDynamics

#: Seconds after the command reaches the stack (or, batched, after the start) before errors count.
SETTLE = 2.0


def run_stack(gait: str, speed: float, frequency: float, duration: float, policy_dir: str, seed: int = 0,
              timeout: float = 900.0, joint: JointDynamics = JointDynamics()) -> dict:
    """Drive the ROS stack (sim model with ``joint`` dynamics) with ``speed`` from t = 0 for
    ``duration`` s of sim time; returns odom times, forward speeds, heights and uprightness.

    The command is a lock-step profile, stamped from t = 0, which the policy and the selector
    take by stamp: a /cmd_vel reached them at whatever sim time discovery took in wall time,
    and the window after it was a guess (on a loaded machine the 3.2 Hz gallop at 1.5 m/s then
    missed the 0.05 m/s tolerance by 0.01)."""
    import tempfile

    from nav_msgs.msg import Odometry

    from multigait_msgs_py import topics
    from multigait_msgs_py.rosutil import SpinningNode, stamp_to_sec

    scratch = tempfile.TemporaryDirectory(prefix="sim2sim_")
    profile = Path(scratch.name) / "hold.yaml"
    profile.write_text(f"rate: 20\nsegments:\n  - hold: {{speed: {float(speed)}, duration: {float(duration) + 5.0}}}\n")
    cfg = StackConfig(mode="lockstep", selector="fixed", gait=gait, frequency=frequency, seed=seed,
                      policy_dir=policy_dir, gaits=gait, profile=str(profile),
                      extra_sim_params={"joint_damping": joint.damping, "joint_frictionloss": joint.frictionloss,
                                        "joint_armature": joint.armature})
    stack = Stack(cfg, quiet=True)
    os.environ["ROS_DOMAIN_ID"] = stack.env["ROS_DOMAIN_ID"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    spinner = SpinningNode("sim2sim")
    node = spinner.node
    data = {"t": [], "v": [], "z": [], "up": []}

    def on_odom(m):
        data["t"].append(stamp_to_sec(m.header.stamp))
        data["v"].append(m.twist.twist.linear.x)
        data["z"].append(m.pose.pose.position.z)
        q = m.pose.pose.orientation
        data["up"].append(1.0 - 2.0 * (q.x * q.x + q.y * q.y))  # cos(tilt)

    node.create_subscription(Odometry, topics.ODOM, on_odom, topics.sensor_qos(depth=1000))
    spinner.start()
    t_wall = time.monotonic()
    try:
        with stack:
            while time.monotonic() - t_wall < timeout:
                time.sleep(0.1)
                if data["t"] and data["t"][-1] >= duration:
                    break
                if stack.failed():
                    raise RuntimeError(f"stack process exited: {stack.failed()}")
    finally:
        spinner.close()
        scratch.cleanup()
    data["wall_s"] = time.monotonic() - t_wall
    data["t_command"] = 0.0  # the profile's commands are stamped from t = 0
    return data


def check(gait: str, speed: float, frequency: float, duration: float = 40.0, policy_dir: str = "",
          tolerance: float = 0.05) -> dict:
    policy_dir = policy_dir or str(policy_file(gait).parent)
    policy = load_policy(Path(policy_dir) / f"{gait}.pt", gait=gait)
    # Both sides run the robot the policy was trained on.
    joint = trained_joint_dynamics(policy.metadata)
    d = run_stack(gait, speed, frequency, duration, policy_dir, joint=joint)
    t = np.array(d["t"]) - d["t_command"]
    v = np.array(d["v"])
    sel = (t >= SETTLE) & (t <= duration)
    # the stack's height, but at once: a sim-to-sim run that dips under it has failed
    fell = bool(np.any(falls.fell(-np.asarray(d["up"]), np.asarray(d["z"]), min_height=falls.STACK_FALL_HEIGHT)))
    stack_rmse = metrics.tracking_rmse(v[sel], np.full(sel.sum(), speed))
    batched = evaluate_commands(policy.module, gait, frequency, np.array([speed]), duration, command_noise=0.0,
                                nthread=1, settle=SETTLE, joint=joint,
                                target_margin=trained_target_margin(policy.metadata),
                                frequency_input=policy.frequency_input)
    b_rmse = batched["tracking_rmse"][0]
    ok = (not fell) and batched["failure_rate"][0] == 0 and abs(stack_rmse - b_rmse) <= tolerance
    return {"gait": gait, "speed": speed, "frequency": frequency, "duration_s": duration, "fell": fell,
            "stack_rmse": stack_rmse, "stack_mean_speed": float(v[sel].mean()), "batched_rmse": b_rmse,
            "batched_failure_rate": batched["failure_rate"][0], "difference": abs(stack_rmse - b_rmse),
            "tolerance": tolerance, "pass": bool(ok), "stack_wall_s": round(d["wall_s"], 1),
            "joint_dynamics": joint.to_metadata()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=GAIT_NAMES)
    ap.add_argument("--speed", type=float, required=True)
    ap.add_argument("--frequency", type=float, required=True)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--policy-dir", default="")
    ap.add_argument("--json", default="")
    a = ap.parse_args(argv)
    r = check(a.gait, a.speed, a.frequency, a.duration, a.policy_dir)
    print(json.dumps(r, indent=1))
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=1))
    return 0 if r["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
