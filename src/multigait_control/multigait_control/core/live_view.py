"""What a live viewer plots, decoded from the stack's messages (ROS-free; the Foxglove bridge feeds it).

One JSON record (``LiveView.snapshot``) per viewer tick, on the bridge's ``/multigait/status``
channel, with named fields so a plot panel can address them (``/multigait/status.vx``):

    t            sim time of the newest /odom (s)
    vx_cmd, wz_cmd   the velocity command in force (/cmd_vel, m/s and rad/s)
    vx, vy, wz   measured base velocity in the body frame (/odom, m/s, rad/s)
    vx_1s        mean forward speed over the last second (m/s)
    cot_1s       cost of transport over the last second (sum |q_dot tau| / (m g |v|), metrics.mean_cot)
    power_w      joint power sum |q_dot tau| of the newest /joint_states (W)
    height       trunk height (m)
    gait, frequency   gait in force (/gait_command) and its frequency (Hz)
    weights      {walk, trot, gallop}: the one-hot (or blended) weights of /gait_command
    phase        four foot phases phi (rad, FR FL RR RL; /gait_phase)
    swing        four swing indicators C of the phase signal (1: should swing)
    contact      four measured contact flags (/foot_contacts)
    warnings     list of strings (stale state, the sim's or the policy's stance)
"""

from __future__ import annotations

import math

import numpy as np

from multigait_control.core import metrics
from multigait_control.core.status import RobotStatus
from multigait_msgs_py.gait_table import GAIT_NAMES

#: JSON Schema of ``LiveView.snapshot`` (for the Foxglove channel).
SNAPSHOT_SCHEMA = {
    "type": "object",
    "properties": {
        **{k: {"type": ["number", "null"]} for k in
           ("t", "vx_cmd", "wz_cmd", "vx", "vy", "wz", "vx_1s", "cot_1s", "power_w", "height", "frequency")},
        "gait": {"type": ["string", "null"]},
        "weights": {"type": "object", "properties": {g: {"type": "number"} for g in GAIT_NAMES}},
        **{k: {"type": "array", "items": {"type": "number"}} for k in ("phase", "swing", "contact")},
        "warnings": {"type": "array", "items": {"type": "string"}},
    },
}


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


class LiveView:
    """Latest values of the stack's streams and a one-second window of speed and power."""

    def __init__(self, window: float = 1.0, stale_after: float = 1.0):
        self.status = RobotStatus(window, stale_after)
        self.t = self.vx = self.vy = self.wz = self.height = self.power = None
        self.vx_cmd = self.wz_cmd = None
        self.weights: dict[str, float] = {}
        self.phase: list[float] = []
        self.swing: list[float] = []
        self.contact: list[float] = []

    def on_cmd_vel(self, vx: float, wz: float) -> None:
        self.vx_cmd, self.wz_cmd = float(vx), float(wz)

    def on_odom(self, t: float, lin_vel_b, ang_vel_b, height: float, wall: float) -> None:
        self.t, self.height = float(t), float(height)
        self.vx, self.vy, self.wz = float(lin_vel_b[0]), float(lin_vel_b[1]), float(ang_vel_b[2])
        self.status.on_odom(t, self.vx, wall)

    def on_joint_states(self, t: float, qd, tau) -> None:
        if len(qd) == len(tau) and len(qd):
            self.power = float(metrics.joint_power(np.asarray(qd, float), np.asarray(tau, float)))
        self.status.on_joint_states(t, qd, tau)

    def on_gait(self, weights, active: str, frequency: float) -> None:
        self.weights = {g: float(w) for g, w in zip(GAIT_NAMES, weights)}
        self.status.on_gait(active, frequency)

    def on_phase(self, phase, swing) -> None:
        self.phase, self.swing = [float(v) for v in phase], [float(v) for v in swing]

    def on_contacts(self, contact) -> None:
        self.contact = [float(v) for v in contact]

    def on_diagnostic(self, name: str, message: str, values: dict) -> None:
        self.status.on_diagnostic(name, message, values)

    def snapshot(self, wall: float) -> dict:
        """The record described in the module docstring (JSON-serialisable; None where not yet known)."""
        gait = self.status.gait
        return {
            "t": _num(self.t), "vx_cmd": _num(self.vx_cmd), "wz_cmd": _num(self.wz_cmd),
            "vx": _num(self.vx), "vy": _num(self.vy), "wz": _num(self.wz),
            "vx_1s": _num(self.status.mean_speed()), "cot_1s": _num(self.status.cot()),
            "power_w": _num(self.power), "height": _num(self.height),
            "gait": gait[0] if gait else None, "frequency": _num(gait[1]) if gait else None,
            "weights": dict(self.weights), "phase": list(self.phase), "swing": list(self.swing),
            "contact": list(self.contact), "warnings": self.status.warnings(wall),
        }
