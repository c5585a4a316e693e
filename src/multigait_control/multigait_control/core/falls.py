"""The fall rule: when the robot is down, for training, the soak and every evaluation.

One rule with two settings, on purpose:

* Training (``fell`` with its defaults, TRAINING_FALL_HEIGHT and no hold): an episode ends the
  instant the trunk is tilted past FALL_TILT_DEG, is under 0.12 m, the physics diverged or
  (where given) a thigh, a calf or the trunk touches the ground. Ending at once keeps the
  value target of a fall sharp, and 0.12 m is under every gait's lowest stride.
* The running stack (``FallCheck``: the soak and the ROS-free evaluations): tilted past
  FALL_TILT_DEG, or under STACK_FALL_HEIGHT (0.15 m) for STACK_FALL_LOW_S (1 s) of sim time. A
  galloping trunk dips under 0.15 m for a stride without falling; a robot that stays there is
  down. The soak has no divergence or body-contact reading, so those terms stay off.

Both are ``fell`` with different parameters, so they cannot drift apart.
"""

from __future__ import annotations

import math

import numpy as np

#: Trunk tilt (deg, between the body's z axis and the world's) beyond which the robot is down.
FALL_TILT_DEG = 60.0
#: The same tilt as the z component of gravity in the body frame (a unit vector): above
#: -cos(FALL_TILT_DEG) = -0.5 the trunk is tilted past it.
FALL_GRAVITY_Z = -0.5
#: Trunk height (m) under which a training episode ends at once.
TRAINING_FALL_HEIGHT = 0.12
#: Trunk height (m) under which the running stack counts the robot low ...
STACK_FALL_HEIGHT = 0.15
#: ... and how long (s of sim time) it must stay low to count as a fall.
STACK_FALL_LOW_S = 1.0


def gravity_z(quat_wxyz) -> float:
    """z component of the unit gravity vector in the body frame, from a unit quaternion
    (w, x, y, z): -1 upright, 0 on its side, 1 upside down."""
    _, x, y, _ = (float(c) for c in quat_wxyz)
    return 2.0 * (x * x + y * y) - 1.0


def tilt_deg(w: float, x: float, y: float, z: float) -> float:
    """Angle (deg) between the body's z axis and the world's, from a unit quaternion."""
    return math.degrees(2.0 * math.asin(min(1.0, math.hypot(x, y))))


def fell(gravity_z, height, diverged=False, body_contact=None, *, min_height: float = TRAINING_FALL_HEIGHT,
         low_s=0.0, low_hold_s: float = 0.0):
    """The robot is down: tilted past FALL_TILT_DEG, diverged, a body zone on the ground (where
    ``body_contact`` is given), or the trunk under ``min_height`` (m) for at least ``low_hold_s``
    (s) already (``low_s``: how long it has been under it, s).

    Scalars or (N,) arrays alike (numpy broadcasting); ``gravity_z`` as ``gravity_z()`` gives it.
    The defaults are training's rule; ``FallCheck`` applies the stack's.
    """
    low = (np.asarray(height) < min_height) & (np.asarray(low_s) >= low_hold_s)
    down = (np.asarray(gravity_z) > FALL_GRAVITY_Z) | low | np.asarray(diverged)
    return down if body_contact is None else down | np.asarray(body_contact)


class FallCheck:
    """The running stack's fall rule on a stream of samples in sim time (the soak and the
    ROS-free evaluations): ``fell`` with ``min_height`` STACK_FALL_HEIGHT and ``low_hold_s``
    STACK_FALL_LOW_S.

    ``dipped`` is True after the sample that ends a stay under the height shorter than the hold
    (a low stride, not a fall).
    """

    def __init__(self, min_height: float = STACK_FALL_HEIGHT, low_hold_s: float = STACK_FALL_LOW_S) -> None:
        self.min_height, self.low_hold_s = min_height, low_hold_s
        self.low_since: float | None = None
        self.dipped = False

    def update(self, t: float, height: float, gravity_z_: float) -> bool:
        """One sample at ``t`` s: trunk ``height`` (m) and ``gravity_z_`` (gravity_z() of the
        trunk's orientation); True once it counts as a fall."""
        self.dipped = False
        if height >= self.min_height:
            self.dipped = self.low_since is not None and t - self.low_since < self.low_hold_s
            self.low_since = None
        elif self.low_since is None:
            self.low_since = t
        low_s = 0.0 if self.low_since is None else t - self.low_since
        return bool(fell(gravity_z_, height, min_height=self.min_height, low_s=low_s, low_hold_s=self.low_hold_s))
