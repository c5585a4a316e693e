"""The ``mpc`` node: the convex-MPC baseline (multigait_control.mpc) as a thin ROS shell.

Subscribes /joint_states (the trigger), /imu (orientation, body angular velocity), /odom
(ground-truth position and body-frame velocity from the sim) and /cmd_vel; publishes
/joint_command with ``effort`` only (12 torques, N m, positions empty), which the sim applies
as they are, its PD off (DESIGN.md; multigait_sim.core.Simulator.set_command). One command per
/joint_states message, stamped with that state's time: the torque loop runs at the sim's
``joint_state_rate`` (200 Hz by default, 1000 for the 1 kHz loop of the ROS-free rollout);
the QP runs inside it at ``mpc_rate``. Run the sim in real time: its lock-step mode advances a
whole 20 ms control period per command, too long to hold a swing leg's torques.

/odom comes at the sim's control rate (50 Hz): between two, the trunk position is carried
forward with its velocity and the latest /imu orientation. Nothing is sent before ``start_after``
s of sim time (the sim's PD stands the spawned robot up meanwhile) nor while any of the three
state topics is missing. A /cmd_vel older than ``cmd_timeout`` s of sim time counts as a stop.

Parameters: ``mpc_rate`` (Hz, default 50), ``start_after`` (s, 0.5), ``cmd_timeout`` (s, 1.0),
``kp_swing`` and ``kd_swing`` (N/m, N s/m; default 1000 and 20). The swing gains are softer
than the 1 kHz rollout's (MPCConfig: 4000 and 60) because this loop is slower and late:
measured on the core with the torques held 5 ms and applied 5 ms late, 4000 / 60 and
4000 / 30 fall over within 5 s at 0.4 m/s, 2000 / 30 falls with 8 ms of delay, 1000 / 20 trots
with 5 and 8 ms (swing error 3.4 and 4.0 cm RMS). With ``joint_state_rate:=1000`` on the sim,
4000 / 60 gives the rollout's controller.
"""

from __future__ import annotations

import time

import numpy as np

from multigait_control.mpc.config import MPCConfig
from multigait_control.mpc.controller import BaseState, MPCController, quat_to_matrix
from multigait_msgs_py import robot, topics
from multigait_msgs_py.rosutil import diagnostic, require, run_node, stamp_to_sec, to_stamp


class MPCNode:
    """Owns the subscriptions and publishers; the controller is multigait_control.mpc.MPCController."""

    def __init__(self, node, params: dict):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Imu, JointState

        require(params, positive=("mpc_rate", "cmd_timeout", "kp_swing", "kd_swing"), non_negative=("start_after",))
        kp, kd = float(params["kp_swing"]), float(params["kd_swing"])
        self.ctrl = MPCController(MPCConfig(mpc_rate=float(params["mpc_rate"]), kp_swing=(kp, kp, kp),
                                            kd_swing=(kd, kd, kd)))
        self.start_after = float(params["start_after"])
        self.cmd_timeout = float(params["cmd_timeout"])
        self.log = node.get_logger()
        self._JointState = JointState
        self.odom = self.imu = None
        self.cmd, self.cmd_time = np.zeros(3), None
        self.ticks, self.tick_s, self.last_diag = 0, [], 0.0
        # Keep only the newest state: a torque loop that fell behind must answer the latest one,
        # not work through a queue of old ones.
        qos = topics.sensor_qos(depth=1)
        self.pub_cmd = node.create_publisher(JointState, topics.JOINT_COMMAND, topics.command_qos())
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_subscription(JointState, topics.JOINT_STATES, self._on_js, qos)
        node.create_subscription(Imu, topics.IMU, self._on_imu, qos)
        node.create_subscription(Odometry, topics.ODOM, self._on_odom, qos)
        node.create_subscription(Twist, topics.CMD_VEL, self._on_cmd_vel, topics.command_qos())
        self.log.info(f"mpc: convex MPC at {params['mpc_rate']} Hz, torques on every /joint_states")

    def _on_imu(self, msg) -> None:
        o = msg.orientation
        w = msg.angular_velocity
        self.imu = (np.array([o.w, o.x, o.y, o.z]), np.array([w.x, w.y, w.z]))

    def _on_odom(self, msg) -> None:
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        self.odom = (stamp_to_sec(msg.header.stamp), np.array([p.x, p.y, p.z]), np.array([v.x, v.y, v.z]))

    def _on_cmd_vel(self, msg) -> None:
        self.cmd = np.array([msg.linear.x, msg.linear.y, msg.angular.z])
        self.cmd_time = None  # stamped with the next state's time

    def _on_js(self, msg) -> None:
        t = stamp_to_sec(msg.header.stamp)
        if t < self.start_after or self.odom is None or self.imu is None:
            return
        names = list(msg.name)
        q, qd = np.asarray(msg.position, float), np.asarray(msg.velocity, float)
        if names != list(robot.JOINT_NAMES):
            order = [names.index(n) for n in robot.JOINT_NAMES]
            q, qd = q[order], qd[order]
        if self.cmd_time is None:
            self.cmd_time = t
        cmd = self.cmd if t - self.cmd_time <= self.cmd_timeout else np.zeros(3)
        t_odom, pos, v_b = self.odom
        quat, w_b = self.imu
        pos = pos + quat_to_matrix(quat) @ v_b * max(t - t_odom, 0.0)
        t0 = time.perf_counter()
        tau = self.ctrl.torques(t, q, qd, BaseState(pos, quat, v_b, w_b), cmd)
        self.tick_s.append(time.perf_counter() - t0)
        out = self._JointState()
        out.header.stamp = to_stamp(t)
        out.name = list(robot.JOINT_NAMES)
        out.effort = tau.tolist()
        self.pub_cmd.publish(out)
        self.ticks += 1
        if t - self.last_diag >= 1.0:
            self.last_diag = t
            self._diag(t)

    def _diag(self, t: float) -> None:
        st = self.ctrl.stats
        tick = np.percentile(self.tick_s, [50, 99]) * 1e3 if self.tick_s else [0.0, 0.0]
        self.tick_s = self.tick_s[-1000:]
        for trace in (st.solve_s, st.touchdown_gap, st.touchdown_vel):
            del trace[:-200]  # a node runs for hours: keep the recent ones
        level = 1 if st.failures else 0
        self.pub_diag.publish(diagnostic(t, "multigait_mpc", level, "running", {
            "ticks": self.ticks, "solves": st.solves, "qp_failures": st.failures,
            "solve_ms_p50": f"{np.median(st.solve_s[-200:]) * 1e3 if st.solve_s else 0.0:.2f}",
            "tick_ms_p50": f"{tick[0]:.3f}", "tick_ms_p99": f"{tick[1]:.3f}"}))


PARAMS = {"mpc_rate": 50.0, "start_after": 0.5, "cmd_timeout": 1.0, "kp_swing": 1000.0, "kd_swing": 20.0}


def main() -> int:
    return run_node("mpc", MPCNode, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
