"""Robot constants for the Unitree A1: the one place that names joints, feet and bodies.

Every other module looks MuJoCo IDs up by these names (never by hard-coded index).
Leg order is FR, FL, RR, RL (the paper's foot index order); joint order per leg is
hip (abduction, about x), thigh (about y), calf (knee, about y).
"""

from __future__ import annotations

import numpy as np

LEGS: tuple[str, ...] = ("FR", "FL", "RR", "RL")
JOINTS_PER_LEG: tuple[str, ...] = ("hip", "thigh", "calf")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}_joint" for leg in LEGS for j in JOINTS_PER_LEG)
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEGS for j in JOINTS_PER_LEG)
FOOT_GEOMS: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
FOOT_SITES: tuple[str, ...] = FOOT_GEOMS
TOUCH_SENSORS: tuple[str, ...] = tuple(f"{leg}_touch" for leg in LEGS)
#: Touch sensors off the feet, per leg thigh then calf (FR_thigh, FR_calf, FL_thigh, ...), then
#: the trunk: normal force (N) of ground contacts in zones around those links (models/a1.xml).
OFF_FOOT_TOUCH_SENSORS: tuple[str, ...] = tuple(f"{leg}_{link}_touch" for leg in LEGS for link in ("thigh", "calf")) \
    + ("trunk_touch",)
FOOTVEL_SENSORS: tuple[str, ...] = tuple(f"{leg}_footvel" for leg in LEGS)
TRUNK_BODY = "trunk"
ROOT_JOINT = "root"
IMU_SITE = "imu"
#: Geoms whose contact with the world counts as a fall (trunk or thigh on the ground).
FALL_GEOMS: tuple[str, ...] = ("trunk",) + tuple(f"{leg}_thigh" for leg in LEGS)
#: The touch sensors that watch the FALL_GEOMS: the thighs FR, FL, RR, RL, then the trunk (not
#: FALL_GEOMS's order), and their indices in OFF_FOOT_TOUCH_SENSORS.
FALL_TOUCH_SENSORS: tuple[str, ...] = tuple(f"{leg}_thigh_touch" for leg in LEGS) + ("trunk_touch",)
FALL_TOUCH_INDEX: tuple[int, ...] = tuple(OFF_FOOT_TOUCH_SENSORS.index(s) for s in FALL_TOUCH_SENSORS)
#: The calves' touch sensors (FR, FL, RR, RL): a calf on the ground is a leg swept flat, which
#: the body-contact criterion counts beside the FALL_GEOMS; their indices in OFF_FOOT_TOUCH_SENSORS.
CALF_TOUCH_SENSORS: tuple[str, ...] = tuple(f"{leg}_calf_touch" for leg in LEGS)
CALF_TOUCH_INDEX: tuple[int, ...] = tuple(OFF_FOOT_TOUCH_SENSORS.index(s) for s in CALF_TOUCH_SENSORS)
#: Normal force (N) over which a touch sensor's zone counts as on the ground (feet and body alike).
CONTACT_FORCE_N = 1.0

#: Thigh (hip pitch joint to knee) and calf (knee to foot centre) lengths (m), as in models/a1.xml.
THIGH_LENGTH = 0.2
CALF_LENGTH = 0.2

NUM_JOINTS = len(JOINT_NAMES)
NUM_LEGS = len(LEGS)

#: Joint position limits (rad), per joint in JOINT_NAMES order.
_HIP = (-0.802851, 0.802851)
_THIGH = (-1.0472, 4.18879)
_CALF = (-2.69653, -0.916298)
JOINT_LOWER = np.array([_HIP[0], _THIGH[0], _CALF[0]] * NUM_LEGS)
JOINT_UPPER = np.array([_HIP[1], _THIGH[1], _CALF[1]] * NUM_LEGS)
#: Motor torque limit (N m), same for every joint.
TORQUE_LIMIT = np.full(NUM_JOINTS, 33.5)
#: Motor speed limit (rad/s).
VELOCITY_LIMIT = 21.0

#: Nominal standing pose (rad): hip 0, calf -1.5, thigh 0.8 front / 1.0 rear. With the
#: low-stiffness PD (kp 20) the same thigh angle on all legs sags into a 14 deg pitch
#: and loads the rear feet 3:1; the rear 1.0 rad stands level (1 deg, 0.27 m, even loads).
DEFAULT_JOINT_POS = np.array([0.0, 0.8, -1.5, 0.0, 0.8, -1.5, 0.0, 1.0, -1.5, 0.0, 1.0, -1.5])
#: Trunk height (m) the robot is spawned at, just above the standing height.
SPAWN_HEIGHT = 0.32
#: Trunk and leg masses (kg; a leg is hip 0.696, thigh 1.013, calf 0.226); the model test
#: checks the MJCF against them.
TRUNK_MASS = 4.713
LEG_MASS = 4 * (0.696 + 1.013 + 0.226)
NOMINAL_MASS = TRUNK_MASS + LEG_MASS
GRAVITY = 9.81
