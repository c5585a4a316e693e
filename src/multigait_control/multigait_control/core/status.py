"""What the robot does, for a one-line terminal status (the teleop's): gait, speed, CoT, warnings.

ROS-free: the teleop node feeds it messages' contents with the wall time of their arrival.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from multigait_control.core import metrics
from multigait_msgs_py.robot import NOMINAL_MASS


class RobotStatus:
    """Sliding-window view of the stack: gait in force, measured forward speed and CoT over
    the last ``window`` s of sim time, and why the picture may be wrong (stale streams, the
    sim's safe stance, the policy node's stance)."""

    def __init__(self, window: float = 1.0, stale_after: float = 1.0):
        self.window, self.stale_after = window, stale_after
        self.speed = deque()  # (sim t, forward speed m/s)
        self.power = deque()  # (sim t, sum |q_dot tau| W)
        self.gait: tuple[str, float] | None = None
        self.last_state_wall: float | None = None
        self.sim_stance = False
        self.policy_stance = False

    def _trim(self, q: deque, t: float) -> None:
        while q and q[0][0] <= t - self.window + 1e-9:
            q.popleft()

    def on_odom(self, t: float, vx: float, wall: float) -> None:
        self.speed.append((t, vx))
        self._trim(self.speed, t)
        self.last_state_wall = wall

    def on_joint_states(self, t: float, qd, tau) -> None:
        if len(qd) == len(tau) and len(qd):
            self.power.append((t, float(metrics.joint_power(np.asarray(qd, float), np.asarray(tau, float)))))
            self._trim(self.power, t)

    def on_gait(self, name: str, frequency: float) -> None:
        self.gait = (name, frequency)

    def on_diagnostic(self, name: str, message: str, values: dict) -> None:
        if name == "multigait_sim" and "safe_stance" in values:
            self.sim_stance = values["safe_stance"] in ("True", "true", True)
        elif name == "multigait_sim" and "safe stance" in message:
            self.sim_stance = True
        if name == "multigait_policy" and "safe" in values:
            self.policy_stance = values["safe"] in ("True", "true", True)

    def mean_speed(self) -> float | None:
        """Mean forward speed (m/s) over the window; None before the first /odom."""
        return float(np.mean([s for _, s in self.speed])) if self.speed else None

    def cot(self) -> float | None:
        """CoT over the window: mean sum |q_dot tau| / (m g |mean speed|) (metrics.mean_cot); None
        before both /odom and /joint_states arrived."""
        v = self.mean_speed()
        if v is None or not self.power:
            return None
        p = float(np.mean([w for _, w in self.power]))
        return float(metrics.mean_cot(np.array([p]), NOMINAL_MASS, np.array([v])))

    def warnings(self, wall: float) -> list[str]:
        """Why the picture may be wrong: no or stale /odom, the sim's or the policy's stance."""
        warn = []
        if self.last_state_wall is None:
            warn.append("WAITING for /odom")
        elif wall - self.last_state_wall > self.stale_after:
            warn.append(f"STALE: no /odom for {wall - self.last_state_wall:.1f} s")
        if self.sim_stance:
            warn.append("SAFE STANCE (sim: no /joint_command)")
        if self.policy_stance:
            warn.append("STANCE (policy: state streams stale)")
        return warn

    def line(self, wall: float) -> str:
        """e.g. ``trot 1.2 Hz | v +0.58 m/s | CoT 0.92`` plus any warning."""
        gait = f"{self.gait[0]} {self.gait[1]:.1f} Hz" if self.gait else "no gait yet"
        v, cot = self.mean_speed(), self.cot()
        speed = "v -" if v is None else f"v {v:+.2f} m/s"
        cot_text = "CoT -" if cot is None else f"CoT {cot:.2f}"
        return " | ".join([gait, speed, cot_text] + self.warnings(wall))
