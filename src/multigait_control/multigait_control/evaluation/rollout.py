"""The stack's control loop in one process, without ROS: the evaluations' 1 kHz rollout.

At each control tick (PolicyRunner's 50 Hz, SimConfig.control_period) the policy runs on the
sim's readings and its joint target goes to the Simulator, which then runs the period's
physics steps (1 kHz) under the PD law, as the sim and policy nodes do over /joint_states and
/joint_command, minus the transport.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from multigait_control.core.policy_runner import PolicyRunner, TickResult
from multigait_msgs_py.codec import GaitCommand
from multigait_sim.core import Readings, Simulator


class Rollout:
    """One Simulator driven by one PolicyRunner, tick by tick."""

    def __init__(self, sim: Simulator, runner: PolicyRunner) -> None:
        self.sim, self.runner = sim, runner

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self.sim.config.control_period

    def reset(self) -> None:
        """The robot standing again, the runner's phase, history and last action cleared."""
        self.sim.reset()
        self.runner.reset()

    def tick(self, command: np.ndarray, gait: GaitCommand) -> TickResult:
        """Run the policy on the current readings under ``command`` ((3,) [v_x m/s, v_y m/s,
        omega_z rad/s]) and ``gait``, and set its joint target; no physics yet."""
        r = self.sim.readings()
        res = self.runner.tick(r.q, r.qd, r.base_quat, r.ang_vel_b, command, gait)
        self.sim.set_target(res.target)
        return res

    def physics(self) -> Iterator[Readings]:
        """The control period's physics steps after a ``tick``, the readings after each (1 ms)."""
        for _ in range(self.sim.steps_per_control):
            self.sim.step()
            yield self.sim.readings()

    def step(self, command: np.ndarray, gait: GaitCommand) -> tuple[TickResult, Readings]:
        """``tick``, then the whole control period of physics: the tick's result and the
        readings at the period's end."""
        res = self.tick(command, gait)
        self.sim.step_control()
        return res, self.sim.readings()
