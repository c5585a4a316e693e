"""The convex MPC on the ROS-free 1 kHz simulator core, for evaluations and tests.

``run_mpc`` drives multigait_sim.core.Simulator with pure joint torques
(Simulator.set_command(effort=...)) computed at every 1 ms physics step from the
simulator's ground-truth trunk state (what the sim node publishes on /odom) and joint
readings; the QP runs at MPCConfig.mpc_rate. ``summarize`` reduces the traces to the
tracking RMSE and both readings of CoT (core.metrics).

    python -m multigait_control.mpc.rollout --speeds 0.375 0.9 1.5 --duration 13 --skip 3
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time as _time

import numpy as np

from multigait_control.core import metrics
from multigait_control.mpc.config import MPCConfig
from multigait_control.mpc.controller import BaseState, MPCController
from multigait_msgs_py import robot
from multigait_sim.core import SimConfig, SimulationDiverged, Simulator

#: Trunk height (m) under which, or trunk z axis component (up vector . z) under which, a run
#: counts as fallen: the training's termination (FALL_HEIGHT 0.12 m, tilt past 60 deg).
FALL_HEIGHT = 0.12
FALL_UP_Z = 0.5


def run_mpc(speed: float, duration: float, seed: int = 0, config: MPCConfig = MPCConfig(),
            sim_config: SimConfig | None = None, settle: float = 0.5, ramp: float = 1.0,
            stop_on_fall: bool = True, torque_period: int = 1) -> dict:
    """Run the MPC forward at ``speed`` m/s for ``duration`` s of sim time after ``settle`` s.

    The robot first stands on the simulator's own PD for ``settle`` s (it is spawned above the
    ground), then the MPC takes over: MPCConfig.stand_time on four feet, then the trot; the
    command rises from 0 to ``speed`` over ``ramp`` s from the hand-over. The torques are computed
    every ``torque_period`` physics steps and held in between (1: the 1 kHz loop; 5: the mpc
    node on the sim's default 200 Hz /joint_states). Traces, one sample per
    1 ms physics step from the hand-over: ``t`` (s, sim time), ``command`` (m/s), ``v`` (m/s,
    trunk-frame forward velocity), ``v_lat`` (m/s), ``yaw_rate`` (rad/s), ``height`` (m),
    ``qd`` (T, 12) rad/s, ``tau`` (T, 12) N m (the applied torques, Readings.tau), ``contact``
    (T, 4) bool, ``stance`` (T, 4) bool the feet the schedule had on the ground; ``mass`` (kg),
    ``fell`` (bool: trunk under FALL_HEIGHT, tilted past 60 deg,
    trunk or thigh on the ground, or the physics diverged), ``fell_at`` (s or None), ``wall_s``
    (wall time of the run), ``stats`` (MPCStats).
    """
    sim = Simulator(dataclasses.replace(sim_config or SimConfig(), seed=seed))
    n_settle = int(round(settle / sim.config.timestep))
    for _ in range(n_settle):
        sim.step()
    ctrl = MPCController(config, mass=sim.mass)
    n = int(round(duration / sim.config.timestep))
    keys = ("t", "command", "v", "v_lat", "yaw_rate", "height", "qd", "tau", "contact", "stance")
    out = {k: [] for k in keys}
    fell_at = None
    t_start = sim.time
    wall = _time.perf_counter()
    r = sim.readings()
    for i in range(n):
        t = r.time - t_start
        v_cmd = speed if ramp <= 0 else speed * min(t / ramp, 1.0)
        if i % torque_period == 0:
            state = BaseState(r.base_pos, r.base_quat, r.lin_vel_b, r.ang_vel_b)
            sim.set_command(effort=ctrl.torques(r.time, r.q, r.qd, state, (v_cmd, 0.0, 0.0)))
        try:
            sim.step()
        except SimulationDiverged:
            fell_at = t
            break
        r = sim.readings()
        for key, val in (("t", r.time - t_start), ("command", v_cmd), ("v", r.lin_vel_b[0]), ("v_lat", r.lin_vel_b[1]),
                         ("yaw_rate", r.ang_vel_b[2]), ("height", r.base_pos[2]), ("qd", r.qd), ("tau", r.tau),
                         ("contact", r.contact), ("stance", ctrl.was_stance.copy())):
            out[key].append(val)
        if fell_at is None and _fallen(sim, r):
            fell_at = r.time - t_start
            if stop_on_fall:
                break
    res = {k: np.asarray(v) for k, v in out.items()}
    res.update(mass=sim.mass, fell=fell_at is not None, fell_at=fell_at, wall_s=_time.perf_counter() - wall,
               stats=ctrl.stats)
    return res


def _fallen(sim: Simulator, r) -> bool:
    w, x, y, _ = r.base_quat
    up_z = 1.0 - 2.0 * (x * x + y * y)
    body = r.off_foot_force[list(robot.FALL_TOUCH_INDEX)] > robot.CONTACT_FORCE_N
    return bool(r.base_pos[2] < FALL_HEIGHT or up_z < FALL_UP_Z or body.any())


def summarize(traces: dict, skip: float = 0.0) -> dict:
    """Tracking and energy over the samples with t >= ``skip`` s, JSON-ready.

    ``rmse`` (m/s) of the forward velocity against the command (core.metrics.tracking_rmse);
    ``mean_speed`` (m/s); ``cot`` (summed absolute joint powers, section 3.3.2's text, the
    project's CoT) and ``cot_net`` (|q_dot^T tau|, eqs. 15 and 24 as printed), both
    core.metrics.mean_cot over the segment; ``power_w`` and ``power_net_w`` (W) their
    numerators; ``fell``. All nan (but ``fell``) when no sample is that late.
    """
    keep = traces["t"] >= skip
    if not keep.any():
        nan = float("nan")
        return {"rmse": nan, "mean_speed": nan, "cot": nan, "cot_net": nan, "power_w": nan, "power_net_w": nan,
                "fell": bool(traces["fell"])}
    terms = metrics.joint_power_terms(traces["qd"][keep], traces["tau"][keep])
    v, mass = traces["v"][keep], traces["mass"]
    return {
        "rmse": round(metrics.tracking_rmse(v, traces["command"][keep]), 4),
        "mean_speed": round(float(np.mean(v)), 4),
        "cot": round(metrics.mean_cot(terms["abs"], mass, v), 4),
        "cot_net": round(metrics.mean_cot(terms["net_abs"], mass, v), 4),
        "power_w": round(float(np.mean(terms["abs"])), 2),
        "power_net_w": round(float(np.mean(terms["net_abs"])), 2),
        "fell": bool(traces["fell"]),
    }


def main(argv=None) -> int:
    """Run the MPC at each of ``--speeds`` and print one JSON line of ``summarize`` per speed."""
    ap = argparse.ArgumentParser(prog="python -m multigait_control.mpc.rollout", description=main.__doc__)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.375, 0.9, 1.5], help="m/s")
    ap.add_argument("--duration", type=float, default=13.0, help="s of sim time per speed after the settle")
    ap.add_argument("--skip", type=float, default=3.0, help="s left out of the summary (start-up)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for speed in args.speeds:
        tr = run_mpc(speed, args.duration, seed=args.seed)
        st = tr["stats"]
        s = summarize(tr, args.skip)
        s.update(speed=speed, fell_at=tr["fell_at"], wall_per_sim_s=round(tr["wall_s"] / args.duration, 2),
                 solve_ms_median=round(1e3 * float(np.median(st.solve_s)), 2), qp_failures=st.failures)
        print(json.dumps(s), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
