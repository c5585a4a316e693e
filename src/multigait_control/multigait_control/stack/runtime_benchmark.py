"""Runtime benchmark (not a test): prints, measured in one run on this machine,

1. sim-core steps per second against raw ``mj_step`` on the same model (target overhead <= 1.5x);
2. lock-step real-time factor with all three nodes running (target >= 2x);
3. policy compute per tick, p50 / p99 (target p99 < 2 ms);
4. /joint_states -> /joint_command latency in real-time mode, p50 / p99 (target p99 < 5 ms),
   measured by a subscriber as the receipt-time difference of the state at a control
   boundary and of the command stamped with it.

    python -m multigait_control.stack.runtime_benchmark [--policy-dir DIR] [--seconds 10] [--json out.json]

Without trained policies it uses untrained ones of the same architecture (same compute).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from multigait_control.core.paths import policy_dir as default_policy_dir


def bench_sim_core(steps: int = 20000) -> dict:
    from multigait_sim.core import SimConfig, Simulator

    sim = Simulator(SimConfig())
    for _ in range(500):
        sim.step()
    t = time.perf_counter()
    for _ in range(steps):
        sim.step()
    ours = steps / (time.perf_counter() - t)
    m, d = sim.model, sim.data
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    raw = steps / (time.perf_counter() - t)
    return {"sim_core_steps_per_s": round(ours), "raw_mj_step_per_s": round(raw), "overhead": round(raw / ours, 3)}


def policy_dir_or_untrained(policy_dir: str) -> tuple[str, bool]:
    from multigait_control.core.policy_file import PolicyIncompatible, load_policy_dir

    try:
        load_policy_dir(policy_dir)
        return policy_dir, False
    except PolicyIncompatible:
        from multigait_control.testing.untrained import write_policy_dir

        tmp = tempfile.mkdtemp(prefix="multigait_bench_")
        write_policy_dir(Path(tmp))
        return tmp, True


def bench_policy_tick(policy_dir: str, ticks: int = 2000) -> dict:
    from multigait_control.core.policy_file import load_policy_dir
    from multigait_control.core.policy_runner import PolicyRunner
    from multigait_msgs_py import robot
    from multigait_msgs_py.codec import GaitCommand

    runner = PolicyRunner(load_policy_dir(policy_dir))
    rng = np.random.default_rng(0)
    gait = GaitCommand.for_gait("trot", 1.2)
    times = []
    for _ in range(ticks):
        q = robot.DEFAULT_JOINT_POS + rng.normal(0, 0.05, 12)
        t = time.perf_counter()
        runner.tick(q, rng.normal(0, 1, 12), np.array([1.0, 0, 0, 0]), rng.normal(0, 0.1, 3),
                    np.array([0.6, 0.0, 0.0]), gait)
        times.append(time.perf_counter() - t)
    ms = np.array(times[100:]) * 1e3
    return {"policy_tick_ms_p50": round(float(np.percentile(ms, 50)), 3),
            "policy_tick_ms_p99": round(float(np.percentile(ms, 99)), 3)}


def bench_stack(policy_dir: str, seconds: float) -> dict:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from multigait_control.stack.bringup import Stack
    from multigait_control.stack.config import StackConfig
    from multigait_msgs_py import topics
    from multigait_msgs_py.rosutil import stamp_to_sec

    out = {}
    for mode in ("lockstep", "realtime"):
        cfg = StackConfig(mode=mode, selector="fixed", gait="trot", frequency=1.2, policy_dir=policy_dir)
        stack = Stack(cfg, quiet=True)
        os.environ["ROS_DOMAIN_ID"] = stack.env["ROS_DOMAIN_ID"]
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        if not rclpy.ok():
            rclpy.init()
        node = rclpy.create_node(f"bench_{mode}")
        js_recv: dict[float, float] = {}
        jc_recv: dict[float, float] = {}
        stamps: list[tuple[float, float]] = []

        def on_js(m, store=js_recv, stamps=stamps):
            t = stamp_to_sec(m.header.stamp)
            now = time.perf_counter()
            store.setdefault(round(t, 4), now)
            stamps.append((now, t))

        def on_jc(m, store=jc_recv):
            store.setdefault(round(stamp_to_sec(m.header.stamp), 4), time.perf_counter())

        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        node.create_subscription(JointState, topics.JOINT_STATES, on_js, qos)
        node.create_subscription(JointState, topics.JOINT_COMMAND, on_jc, qos)
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        with stack:
            t_end = None
            deadline = time.perf_counter() + seconds + 60
            while time.perf_counter() < deadline:
                ex.spin_once(timeout_sec=0.01)
                if len(jc_recv) > 20 and t_end is None:
                    t_start, n0 = time.perf_counter(), len(stamps)
                    t_end = t_start + seconds
                if t_end is not None and time.perf_counter() > t_end:
                    break
        window = stamps[n0:]
        wall = window[-1][0] - window[0][0]
        sim = window[-1][1] - window[0][1]
        if mode == "lockstep":
            out["lockstep_real_time_factor"] = round(sim / wall, 2)
        else:
            lat = [(jc_recv[k] - js_recv[k]) * 1e3 for k in jc_recv if k in js_recv and k > window[0][1]]
            out["realtime_state_to_command_ms_p50"] = round(float(np.percentile(lat, 50)), 3)
            out["realtime_state_to_command_ms_p99"] = round(float(np.percentile(lat, 99)), 3)
            out["realtime_real_time_factor"] = round(sim / wall, 3)
        ex.remove_node(node)
        node.destroy_node()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy-dir", default="")
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds per stack measurement")
    ap.add_argument("--json", default="")
    a = ap.parse_args(argv)
    pdir, untrained = policy_dir_or_untrained(a.policy_dir or default_policy_dir())
    res = {"machine": f"{os.cpu_count()} CPUs", "untrained_policies": untrained}
    res.update(bench_sim_core())
    res.update(bench_policy_tick(pdir))
    res.update(bench_stack(pdir, a.seconds))
    print(f"sim core          {res['sim_core_steps_per_s']:>8} steps/s   raw mj_step {res['raw_mj_step_per_s']} /s"
          f"   overhead {res['overhead']:.2f}x (target <= 1.5x)")
    print(f"lock-step RTF     {res['lockstep_real_time_factor']:>8.2f}x        (target >= 2x)")
    print(f"policy tick       p50 {res['policy_tick_ms_p50']:.3f} ms  p99 {res['policy_tick_ms_p99']:.3f} ms"
          "  (target p99 < 2 ms)")
    print(f"state->command    p50 {res['realtime_state_to_command_ms_p50']:.3f} ms  "
          f"p99 {res['realtime_state_to_command_ms_p99']:.3f} ms  (target p99 < 5 ms; real time)")
    if untrained:
        print("(untrained policies of the trained architecture: same compute)")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
