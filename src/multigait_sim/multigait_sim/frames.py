"""The robot's TF tree from the MuJoCo model and a joint configuration (ROS-free).

Frames follow REP-105 and what robot_state_publisher would publish for the URDF of
``multigait_sim.urdf`` (same link names, same frames):

* ``odom -> base_link``: the trunk's pose in the world, from the free joint (ground truth:
  the simulator's world frame is ``odom``, which starts at the robot's spawn point);
* ``<parent link> -> <child link>`` for each of the 12 revolute joints: the body's fixed
  offset in its parent (``body_pos``, ``body_quat``) times the rotation about the joint's
  axis by the joint angle (the URDF requires the joint at the body origin, so it is exact);
* ``<calf> -> <foot>`` for the four foot sites: fixed, the /tf_static part.

Transforms are ``Transform(parent, child, translation (3,) m, rotation (4,) w x y z)``,
computed from ``qpos`` alone, so they are exact at the state's time stamp.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from multigait_msgs_py import robot

ODOM = "odom"
BASE_LINK = "base_link"


@dataclass(frozen=True)
class Transform:
    """Pose of ``child`` in ``parent``: translation (m) and unit quaternion (w, x, y, z)."""

    parent: str
    child: str
    translation: np.ndarray
    rotation: np.ndarray


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _axis_quat(axis: np.ndarray, angle: float) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_axisAngle2Quat(out, axis, angle)
    return out


class FrameTree:
    """The TF tree of the A1 in ``model``: moving transforms from ``qpos``, fixed ones once.

    Raises ValueError if the model lacks the trunk, a foot site, or has a robot body whose
    hinge is not at its origin (the URDF could not express it either).
    """

    def __init__(self, model: mujoco.MjModel):
        m = model
        trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.TRUNK_BODY)
        if trunk < 0:
            raise ValueError(f"model has no body {robot.TRUNK_BODY!r}")
        root = m.body_jntadr[trunk]
        if root < 0 or m.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError("the trunk must carry the free joint")
        self._root_qpos = int(m.jnt_qposadr[root])
        names = {trunk: BASE_LINK}
        # (parent link, child link, body_pos, body_quat, axis, qpos address)
        self._joints: list[tuple[str, str, np.ndarray, np.ndarray, np.ndarray, int]] = []
        for b in range(trunk + 1, m.nbody):
            if m.body_parentid[b] not in names:
                continue
            names[b] = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
            j = m.body_jntadr[b]
            if m.body_jntnum[b] != 1 or m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or np.any(m.jnt_pos[j] != 0):
                raise ValueError(f"body {names[b]!r} needs one hinge at its origin")
            self._joints.append((names[m.body_parentid[b]], names[b], m.body_pos[b].copy(), m.body_quat[b].copy(),
                                 m.jnt_axis[j].copy(), int(m.jnt_qposadr[j])))
        self._static: list[Transform] = []
        for site in robot.FOOT_SITES:
            s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
            if s < 0 or m.site_bodyid[s] not in names:
                raise ValueError(f"robot has no site {site!r}")
            self._static.append(Transform(names[m.site_bodyid[s]], site, m.site_pos[s].copy(), m.site_quat[s].copy()))

    @property
    def links(self) -> list[str]:
        """Every frame below odom, parents before children."""
        return [BASE_LINK] + [j[1] for j in self._joints] + [t.child for t in self._static]

    def moving(self, qpos: np.ndarray) -> list[Transform]:
        """odom -> base_link and one transform per joint, for the configuration ``qpos`` (model.nq,)."""
        q = np.asarray(qpos, dtype=float)
        a = self._root_qpos
        quat = q[a + 3:a + 7] / np.linalg.norm(q[a + 3:a + 7])
        out = [Transform(ODOM, BASE_LINK, q[a:a + 3].copy(), quat)]
        for parent, child, pos, body_quat, axis, adr in self._joints:
            out.append(Transform(parent, child, pos, _quat_mul(body_quat, _axis_quat(axis, q[adr]))))
        return out

    def static(self) -> list[Transform]:
        """The fixed transforms (each calf to its foot contact point), for /tf_static."""
        return list(self._static)
