"""The URDF generated from the MuJoCo model agrees with it: names, limits, mass and foot kinematics."""

import io

import mujoco
import numpy as np
import pytest

from multigait_msgs_py import robot
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.urdf import BASE_LINK, main, urdf_from_model

yourdfpy = pytest.importorskip("yourdfpy")


@pytest.fixture(scope="module")
def model():
    return load_spec().compile()


@pytest.fixture(scope="module")
def urdf(model):
    text = urdf_from_model(model)
    return yourdfpy.URDF.load(io.BytesIO(text.encode()), load_meshes=False, build_scene_graph=True,
                              build_collision_scene_graph=False, load_collision_meshes=False)


def test_urdf_joints_limits_and_links(urdf):
    assert urdf.validate()
    assert urdf.base_link == BASE_LINK
    assert list(urdf.actuated_joint_names) == list(robot.JOINT_NAMES)
    for j, name in enumerate(robot.JOINT_NAMES):
        joint = urdf.joint_map[name]
        assert joint.type == "revolute"
        assert joint.limit.lower == pytest.approx(robot.JOINT_LOWER[j], abs=1e-12)
        assert joint.limit.upper == pytest.approx(robot.JOINT_UPPER[j], abs=1e-12)
        assert joint.limit.effort == pytest.approx(robot.TORQUE_LIMIT[j])
        assert joint.limit.velocity == pytest.approx(robot.VELOCITY_LIMIT)
    for leg in robot.LEGS:
        for part in ("hip", "thigh", "calf", "foot"):
            assert f"{leg}_{part}" in urdf.link_map


def test_urdf_mass_and_inertia_match_model(model, urdf):
    ids = RobotIds.from_model(model)
    robot_bodies = [b for b in range(model.nbody) if b == ids.trunk_body or _descends(model, b, ids.trunk_body)]
    urdf_mass = sum(link.inertial.mass for link in urdf.robot.links if link.inertial is not None)
    assert urdf_mass == pytest.approx(float(np.sum(model.body_mass[robot_bodies])), abs=1e-6)
    # The trunk's MJCF fullinertia must come back unchanged after MuJoCo's diagonalisation.
    trunk_inertia = urdf.link_map[BASE_LINK].inertial.inertia
    expected = np.array([[0.0158533, -3.66e-05, -6.11e-05], [-3.66e-05, 0.0377999, -2.75e-05],
                         [-6.11e-05, -2.75e-05, 0.0456542]])
    np.testing.assert_allclose(trunk_inertia, expected, atol=1e-10)


def test_urdf_foot_kinematics_match_mujoco(model, urdf):
    ids = RobotIds.from_model(model)
    data = mujoco.MjData(model)
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in robot.FOOT_SITES]
    rng = np.random.default_rng(20240611)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER)
        data.qpos[:] = 0.0
        data.qpos[3] = 1.0  # root: trunk at the world origin, identity orientation
        data.qpos[ids.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        urdf.update_cfg(dict(zip(robot.JOINT_NAMES, q)))
        for site, name in zip(sites, robot.FOOT_SITES):
            mj_foot = data.site_xpos[site] - data.xpos[ids.trunk_body]
            urdf_foot = urdf.get_transform(frame_to=name, frame_from=BASE_LINK)[:3, 3]
            worst = max(worst, float(np.max(np.abs(mj_foot - urdf_foot))))
    assert worst < 1e-3, f"max foot position error {worst:.3g} m"


def test_main_writes_file(tmp_path):
    out = tmp_path / "a1.urdf"
    assert main(["-o", str(out)]) == 0
    assert out.read_text().startswith('<?xml version="1.0"?>')


def _descends(m, body, ancestor):
    while body > 0:
        body = m.body_parentid[body]
        if body == ancestor:
            return True
    return False
