"""A URDF of the A1 built from the compiled MuJoCo model, so the URDF and ``models/a1.xml`` never disagree.

Usage: ``python -m multigait_sim.urdf [-o FILE]`` prints the URDF (or writes it to FILE).

Contract of the generated URDF (SI units: m, kg, kg m^2, rad, N m, rad/s):

* Links: ``base_link`` is the trunk body's frame (REP-105; the MuJoCo free joint ``root`` is left out,
  so the URDF describes a floating-base robot); every other body of the robot becomes a link of the same
  name (``FR_hip``, ``FR_thigh``, ``FR_calf``, ...) whose frame is the MuJoCo body frame.
* Joints: each hinge becomes a revolute joint named as in ``robot.JOINT_NAMES`` with the MuJoCo axis,
  ``jnt_range`` as limits, the driving actuator's force range (times its gear) as effort,
  ``robot.VELOCITY_LIMIT`` as velocity and the DOF's ``dof_damping`` / ``dof_frictionloss`` as dynamics.
* Feet: each site of ``robot.FOOT_SITES`` gets a link of the same name (``FR_foot``, ...) on a fixed
  joint at the site's pose, so TF reaches the foot contact point used by the simulator.
* Inertials: mass, centre of mass and the full inertia tensor about the centre of mass, expressed in the
  link frame (MuJoCo stores it diagonal in a principal frame; it is rotated here).
* Geometry: boxes, spheres and cylinders map one to one; a capsule becomes a cylinder plus a sphere at
  each end. Every geom is a visual; geoms that take part in contacts (contype or conaffinity non-zero)
  are also collisions.
"""

from __future__ import annotations

import argparse
import sys
from xml.etree import ElementTree as ET

import mujoco
import numpy as np

from multigait_msgs_py import robot

BASE_LINK = "base_link"
ROBOT_NAME = "a1"


def _num(values) -> str:
    # 12 significant digits round-trip every value the MJCF writes; "+ 0.0" turns -0 into 0.
    return " ".join(f"{float(v) + 0.0:.12g}" for v in np.atleast_1d(values))


def _quat2mat(quat: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


def _rpy(rot: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix."""
    pitch = np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0]))
    if np.hypot(rot[0, 0], rot[1, 0]) < 1e-9:
        # Gimbal lock: only roll -/+ yaw is defined, so all of it goes into roll.
        return np.array([np.arctan2(-rot[1, 2], rot[1, 1]), pitch, 0.0])
    return np.array([np.arctan2(rot[2, 1], rot[2, 2]), pitch, np.arctan2(rot[1, 0], rot[0, 0])])


def _origin(parent: ET.Element, pos, quat=None) -> None:
    rpy = np.zeros(3) if quat is None else _rpy(_quat2mat(quat))
    ET.SubElement(parent, "origin", xyz=_num(pos), rpy=_num(rpy))


def _name(m: mujoco.MjModel, obj: mujoco.mjtObj, idx: int) -> str:
    return mujoco.mj_id2name(m, obj, idx) or f"{obj.name[6:].lower()}{idx}"


def _robot_bodies(m: mujoco.MjModel, trunk: int) -> list[int]:
    # MuJoCo numbers every body after its parent, so one pass in id order collects the subtree.
    bodies = [trunk]
    for b in range(trunk + 1, m.nbody):
        if m.body_parentid[b] in bodies:
            bodies.append(b)
    return bodies


def _inertial(link: ET.Element, m: mujoco.MjModel, b: int) -> None:
    rot = _quat2mat(m.body_iquat[b])
    tensor = rot @ np.diag(m.body_inertia[b]) @ rot.T
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, m.body_ipos[b])
    ET.SubElement(inertial, "mass", value=_num(m.body_mass[b]))
    ET.SubElement(inertial, "inertia", ixx=_num(tensor[0, 0]), ixy=_num(tensor[0, 1]), ixz=_num(tensor[0, 2]),
                  iyy=_num(tensor[1, 1]), iyz=_num(tensor[1, 2]), izz=_num(tensor[2, 2]))


def _shapes(m: mujoco.MjModel, g: int) -> list[tuple[str, dict, np.ndarray]]:
    """(URDF shape, attributes, centre in the geom frame) of the primitives that make up geom ``g``."""
    size, kind, centre = m.geom_size[g], m.geom_type[g], np.zeros(3)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return [("box", {"size": _num(2 * size)}, centre)]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return [("sphere", {"radius": _num(size[0])}, centre)]
    cylinder = ("cylinder", {"radius": _num(size[0]), "length": _num(2 * size[1])}, centre)
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return [cylinder]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        # URDF has no capsule; the cylinder and two end spheres enclose exactly the same volume.
        ends = [("sphere", {"radius": _num(size[0])}, np.array([0.0, 0.0, s * size[1]])) for s in (-1, 1)]
        return [cylinder, *ends]
    raise ValueError(f"geom {_name(m, mujoco.mjtObj.mjOBJ_GEOM, g)!r}: type {kind} has no URDF primitive")


def _geometry(link: ET.Element, m: mujoco.MjModel, b: int) -> None:
    for g in np.flatnonzero(m.geom_bodyid == b):
        name = _name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        rot = _quat2mat(m.geom_quat[g])
        collides = bool(m.geom_contype[g] or m.geom_conaffinity[g])
        for k, (shape, attrs, centre) in enumerate(_shapes(m, g)):
            part = name if k == 0 else f"{name}_end{k}"
            for tag in ("visual", "collision") if collides else ("visual",):
                elem = ET.SubElement(link, tag, name=part)
                _origin(elem, m.geom_pos[g] + rot @ centre, m.geom_quat[g])
                ET.SubElement(ET.SubElement(elem, "geometry"), shape, **attrs)
                if tag == "visual":
                    material = ET.SubElement(elem, "material", name=f"{part}_material")
                    # rgba is float32 in MjModel; 6 digits drop the float32 noise (0.800000011921).
                    ET.SubElement(material, "color", rgba=_num(np.round(m.geom_rgba[g].astype(float), 6)))


def _effort(m: mujoco.MjModel, j: int) -> float:
    for a in range(m.nu):
        if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_trnid[a, 0] == j:
            if m.actuator_forcelimited[a]:
                return float(np.max(np.abs(m.actuator_forcerange[a])) * abs(m.actuator_gear[a, 0]))
    # No force-limited actuator: the motor's rated torque is the only bound there is.
    return float(robot.TORQUE_LIMIT[robot.JOINT_NAMES.index(_name(m, mujoco.mjtObj.mjOBJ_JOINT, j))])


def _joint(urdf: ET.Element, m: mujoco.MjModel, b: int, parent: str, child: str) -> None:
    joints = np.flatnonzero(m.jnt_bodyid == b)
    if len(joints) > 1 or (len(joints) == 1 and m.jnt_type[joints[0]] != mujoco.mjtJoint.mjJNT_HINGE):
        raise ValueError(f"body {child!r}: a URDF link takes one hinge or none")
    if len(joints) == 0:
        joint = ET.SubElement(urdf, "joint", name=f"{child}_fixed", type="fixed")
    else:
        j = int(joints[0])
        if np.any(m.jnt_pos[j] != 0):
            # A URDF joint sits at the child link's origin; an offset anchor would move the link frame.
            raise ValueError(f"joint of body {child!r} must sit at the body origin")
        limited = bool(m.jnt_limited[j])
        joint = ET.SubElement(urdf, "joint", name=_name(m, mujoco.mjtObj.mjOBJ_JOINT, j),
                              type="revolute" if limited else "continuous")
    _origin(joint, m.body_pos[b], m.body_quat[b])
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if len(joints) == 1:
        dof = m.jnt_dofadr[j]
        ET.SubElement(joint, "axis", xyz=_num(m.jnt_axis[j]))
        limit = {"effort": _num(_effort(m, j)), "velocity": _num(robot.VELOCITY_LIMIT)}
        if limited:
            limit.update(lower=_num(m.jnt_range[j, 0]), upper=_num(m.jnt_range[j, 1]))
        ET.SubElement(joint, "limit", **limit)
        ET.SubElement(joint, "dynamics", damping=_num(m.dof_damping[dof]), friction=_num(m.dof_frictionloss[dof]))


def urdf_from_model(model: mujoco.MjModel | None = None) -> str:
    """The URDF (XML text) of the robot in ``model``; see the module docstring for links, joints and frames.

    Args:
        model: a compiled model holding the A1 (body ``robot.TRUNK_BODY`` and its subtree). None loads
            ``multigait_sim.model.load_spec()`` and writes the default ``JointDynamics`` into it, the
            passive dynamics the simulator runs with.

    Raises:
        ValueError: the model lacks the trunk or a foot site, or has a part the URDF cannot express
            (a ball or slide joint, two joints in one body, a joint off its body origin, a mesh geom).
    """
    if model is None:
        from multigait_sim.dynamics import JointDynamics, apply_joint_dynamics
        from multigait_sim.model import RobotIds, load_spec

        model = load_spec().compile()
        apply_joint_dynamics(model, RobotIds.from_model(model).dof_adr, JointDynamics())
    m = model
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.TRUNK_BODY)
    if trunk < 0:
        raise ValueError(f"model has no body {robot.TRUNK_BODY!r}")
    bodies = _robot_bodies(m, trunk)
    names = {b: BASE_LINK if b == trunk else _name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies}

    urdf = ET.Element("robot", name=ROBOT_NAME)
    for b in bodies:
        link = ET.SubElement(urdf, "link", name=names[b])
        _inertial(link, m, b)
        _geometry(link, m, b)
        if b != trunk:
            _joint(urdf, m, b, names[m.body_parentid[b]], names[b])

    for site_name in robot.FOOT_SITES:
        s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site_name)
        if s < 0 or m.site_bodyid[s] not in names:
            raise ValueError(f"robot has no site {site_name!r}")
        ET.SubElement(urdf, "link", name=site_name)
        joint = ET.SubElement(urdf, "joint", name=f"{site_name}_fixed", type="fixed")
        _origin(joint, m.site_pos[s], m.site_quat[s])
        ET.SubElement(joint, "parent", link=names[m.site_bodyid[s]])
        ET.SubElement(joint, "child", link=site_name)

    ET.indent(urdf)
    header = "<!-- Generated by multigait_sim.urdf from the MuJoCo A1 model (models/a1.xml); do not edit. -->\n"
    return '<?xml version="1.0"?>\n' + header + ET.tostring(urdf, encoding="unicode") + "\n"


def main(argv: list[str] | None = None) -> int:
    """Command line: print the URDF, or write it to ``-o FILE``."""
    parser = argparse.ArgumentParser(prog="python -m multigait_sim.urdf", description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", help="file to write (default: standard output)")
    args = parser.parse_args(argv)
    text = urdf_from_model()
    if args.output:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
