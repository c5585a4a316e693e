"""The real-time sim node under a late controller: its timing report, and max_command_delay_ms."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from multigait_msgs_py import robot, topics
from multigait_msgs_py.rosutil import SpinningNode, stamp_to_sec

pytestmark = pytest.mark.ros

#: every STALL_EVERY-th control-boundary state is answered STALL_S of wall time late
STALL_EVERY, STALL_S = 10, 0.09


class _LateController:
    """Answers each control-boundary /joint_states with the standing pose, stamped with the
    state's time; every STALL_EVERY-th answer comes STALL_S late (a descheduled policy)."""

    def __init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState

        self._spin = SpinningNode("late_controller")
        n = self._spin.node
        self._JointState = JointState
        self.pub = n.create_publisher(JointState, topics.JOINT_COMMAND, topics.command_qos())
        self.answered = 0
        self.reports: list[dict] = []
        self.stance_warnings = 0
        n.create_subscription(JointState, topics.JOINT_STATES, self._on_state, topics.sensor_qos())
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, 50)
        self._spin.start()

    def _on_state(self, msg) -> None:
        t = stamp_to_sec(msg.header.stamp)
        k = round(t / 0.02)
        if abs(t - 0.02 * k) > 1e-6:
            return  # not a control boundary
        self.answered += 1
        if self.answered % STALL_EVERY == 0:
            time.sleep(STALL_S)
        cmd = self._JointState()
        cmd.header.stamp = msg.header.stamp
        cmd.name = list(robot.JOINT_NAMES)
        cmd.position = robot.DEFAULT_JOINT_POS.tolist()
        self.pub.publish(cmd)

    def _on_diag(self, msg) -> None:
        for st in msg.status:
            if st.name != "multigait_sim":
                continue
            values = {kv.key: kv.value for kv in st.values}
            if "safe stance" in st.message:
                self.stance_warnings += 1
            if "periods_missed" in values and int(values["periods"]) > 0:
                self.reports.append(values)

    def close(self) -> None:
        self._spin.close()


def _run(tmp_path, name: str, *params: str) -> _LateController:
    log = open(tmp_path / f"{name}.log", "w")
    args = [sys.executable, "-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=realtime"]
    for p in params:
        args += ["-p", p]
    sim = subprocess.Popen(args, env=dict(os.environ, PYTHONUNBUFFERED="1"), stdout=log, stderr=subprocess.STDOUT)
    c = _LateController()
    try:
        deadline = time.monotonic() + 90
        while len(c.reports) < 5:  # five one-second reports with the controller running
            assert time.monotonic() < deadline, (tmp_path / f"{name}.log").read_text()
            time.sleep(0.1)
    finally:
        c.close()
        sim.terminate()
        sim.wait(timeout=15)
        log.close()
    return c


def test_a_late_controller_is_reported_and_max_command_delay_holds_the_physics_for_it(tmp_path):
    free = _run(tmp_path, "free", "max_command_delay_ms:=0.0")
    held = _run(tmp_path, "held")  # the default: one control period
    r_free, r_held = free.reports[1:], held.reports[1:]  # past the first, partial second
    stalls = 50 // STALL_EVERY  # per one-second report

    # without the hold: the sim steps on through each 90 ms stall, so periods go without a
    # command, the late answer lands more than one period after its state, and the stance comes
    assert sum(int(r["periods_missed"]) for r in r_free) >= 2 * stalls * len(r_free)
    assert max(float(r["command_delay_ms_max"]) for r in r_free) > 60.0
    assert sum(int(r["commands_late"]) for r in r_free) >= len(r_free)
    assert free.stance_warnings >= 1
    assert all(float(r["paused_s"]) == 0.0 for r in r_free)

    # with it: the physics waits once a state is 20 ms old, so no command is applied later than
    # that (a stall still misses the period its state waits through), no stance, and the wall
    # time held is reported
    assert all(int(r["commands_late"]) == 0 for r in r_held), r_held
    assert max(float(r["command_delay_ms_max"]) for r in r_held) <= 20.0 + 1e-6
    assert sum(float(r["paused_s"]) for r in r_held) > 0.1
    assert held.stance_warnings == 0
