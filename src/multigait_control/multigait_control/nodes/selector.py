"""The ``selector`` node: publishes /gait_command at 5 Hz of sim time.

Modes (parameter ``mode``):
    fsm     Table 5 on the filtered forward speed command;
    fixed   ``gait`` at ``frequency`` Hz (offsets and duty from Table 4; frequency <= 0: nominal);
    learned a TorchScript selector at ``<policy_dir>/selector.pt`` (a clear startup error without it).

A tick is due whenever /clock crosses a multiple of ``period`` (0.2 s); the sim publishes
/clock at every control boundary, so in lock-step the tick falls exactly on the slot. /cmd_vel is
validated by multigait_control.core.selection.CommandFilter (NaN/inf rejected, range
clamped with a warning, a stale command decays to standing).

Parameters: mode, gait, frequency, period, policy_dir, cmd_timeout.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from multigait_control.core.paths import policy_dir as default_policy_dir
from multigait_control.core.selection import CommandFilter, CommandLimits, LearnedSelector, fixed_select, fsm_select
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import gait_command_msg
from multigait_msgs_py.rosutil import diagnostic, run_node, stamp_to_sec

EPS = 1e-6


class SelectorNode:
    def __init__(self, node, params: dict):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float32MultiArray

        self.node = node
        self.log = node.get_logger()
        self.mode = params["mode"]
        self.period = params["period"]
        if self.mode == "fixed":
            self.fixed = fixed_select(params["gait"], params["frequency"])
        elif self.mode == "learned":
            path = Path(params["policy_dir"] or default_policy_dir()) / "selector.pt"
            self.learned = LearnedSelector(path)
        elif self.mode != "fsm":
            raise ValueError(f"mode must be learned, fsm or fixed, got {self.mode!r}")
        self.filter = CommandFilter(CommandLimits(timeout=params["cmd_timeout"]))
        self.last_slot: int | None = None
        self.last_js = None
        self.current = None
        self.switches = 0
        self.pub = node.create_publisher(Float32MultiArray, topics.GAIT_COMMAND, topics.gait_qos())
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_subscription(Twist, topics.CMD_VEL, self._on_cmd_vel, topics.command_qos())
        node.create_subscription(Clock, topics.CLOCK, self._on_clock, topics.clock_qos())
        if self.mode == "learned":
            # Only the learned selector looks at the robot; fsm and fixed need the clock alone,
            # which spares them 500 to 1000 /joint_states callbacks per second.
            node.create_subscription(JointState, topics.JOINT_STATES, self._on_js, topics.sensor_qos())
            node.create_subscription(Imu, topics.IMU, lambda m: None, topics.sensor_qos())
            node.create_subscription(Float32MultiArray, topics.HEIGHT_MAP, lambda m: None, topics.sensor_qos())
        self.log.info(f"selector: mode={self.mode}")

    def _on_cmd_vel(self, msg) -> None:
        self.filter.update_twist(msg, time.monotonic(), self.log)

    def _on_js(self, msg) -> None:
        if list(msg.name) == list(robot.JOINT_NAMES):
            self.last_js = msg

    def _on_clock(self, msg) -> None:
        t = stamp_to_sec(msg.clock)
        slot = int(np.floor(t / self.period + EPS))
        if self.last_slot is not None and slot <= self.last_slot:
            if slot < self.last_slot:
                self.log.warn("sim time went backwards: restarting the selector's clock")
                self.last_slot = None
            return
        self.last_slot = slot
        self._tick(slot * self.period)

    def _tick(self, t: float) -> None:
        command = self.filter.current(time.monotonic())
        if self.mode == "fixed":
            cmd = self.fixed
        elif self.mode == "fsm":
            cmd = fsm_select(command[0])
        else:
            # The learned selector's observation (height map, command, proprioceptive history,
            # previous theta) is defined by the selector-training issue; until a selector.pt
            # of that format exists this branch is unreachable (startup refuses the mode).
            self.log.error("learned selector observation not available; using the FSM", throttle_duration_sec=10.0)
            cmd = fsm_select(command[0])
        if self.current is not None and (
            cmd.active_gait != self.current.active_gait or abs(cmd.frequency - self.current.frequency) > 1e-6
        ):
            self.switches += 1
            self.log.info(f"t={t:.2f} s: {self.current.active_gait} {self.current.frequency:.1f} Hz -> "
                          f"{cmd.active_gait} {cmd.frequency:.1f} Hz (v*={command[0]:.2f} m/s)")
        self.current = cmd
        self.pub.publish(gait_command_msg(cmd))
        if self.last_slot % 25 == 0:
            self.pub_diag.publish(diagnostic(t, "multigait_selector", 0, "running", {
                "mode": self.mode, "gait": cmd.active_gait, "frequency": f"{cmd.frequency:.2f}",
                "switches": self.switches, "command_stale": self.filter.stale(time.monotonic())}))


PARAMS = {
    "mode": "fsm",
    "gait": "trot",
    "frequency": 0.0,
    "period": 0.2,
    "policy_dir": "",
    "cmd_timeout": 1.0,
}


def main() -> int:
    return run_node("selector", SelectorNode, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
