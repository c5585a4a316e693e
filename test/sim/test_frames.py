"""The TF tree computed from qpos reaches every body and foot where MuJoCo's kinematics put them."""

import io

import mujoco
import numpy as np
import pytest

from multigait_msgs_py import robot
from multigait_sim.frames import BASE_LINK, ODOM, FrameTree
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.urdf import urdf_from_model


@pytest.fixture(scope="module")
def model():
    return load_spec().compile()


def _pose(transform):
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, transform.rotation)
    pose = np.eye(4)
    pose[:3, :3] = rot.reshape(3, 3)
    pose[:3, 3] = transform.translation
    return pose


def _world_poses(tree, qpos):
    world = {ODOM: np.eye(4)}
    for t in tree.moving(qpos) + tree.static():
        assert t.parent in world, f"{t.child}'s parent {t.parent} comes after it"
        world[t.child] = world[t.parent] @ _pose(t)
    return world


def _random_state(model, rng):
    ids = RobotIds.from_model(model)
    data = mujoco.MjData(model)
    data.qpos[:3] = rng.uniform([-5, -5, 0.2], [5, 5, 0.5])
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    data.qpos[ids.qpos_adr] = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER)
    mujoco.mj_kinematics(model, data)
    return data


def test_tree_matches_mujoco_kinematics_at_random_states(model):
    tree = FrameTree(model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        data = _random_state(model, rng)
        world = _world_poses(tree, data.qpos)
        for b in range(model.nbody):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
            link = BASE_LINK if name == robot.TRUNK_BODY else name
            if link not in world:
                continue
            np.testing.assert_allclose(world[link][:3, 3], data.xpos[b], atol=1e-9)
            np.testing.assert_allclose(world[link][:3, :3], data.xmat[b].reshape(3, 3), atol=1e-9)
        for site in robot.FOOT_SITES:
            s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            np.testing.assert_allclose(world[site][:3, 3], data.site_xpos[s], atol=1e-9)


def test_tree_has_the_urdf_links_and_joints(model):
    yourdfpy = pytest.importorskip("yourdfpy")
    urdf = yourdfpy.URDF.load(io.BytesIO(urdf_from_model(model).encode()), load_meshes=False,
                              build_scene_graph=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)
    tree = FrameTree(model)
    assert sorted(tree.links) == sorted(urdf.link_map)
    edges = {(t.parent, t.child) for t in tree.moving(np.r_[0, 0, 0.3, 1, 0, 0, 0, np.zeros(12)])[1:]}
    urdf_edges = {(j.parent, j.child) for j in urdf.joint_map.values() if j.type == "revolute"}
    assert edges == urdf_edges
    fixed = {(t.parent, t.child) for t in tree.static()}
    assert fixed == {(j.parent, j.child) for j in urdf.joint_map.values() if j.type == "fixed"}


def test_unnormalised_base_quaternion_gives_a_unit_rotation(model):
    qpos = np.r_[0, 0, 0.3, 2.0, 0, 0, 0, np.zeros(12)]
    base = FrameTree(model).moving(qpos)[0]
    assert (base.parent, base.child) == (ODOM, BASE_LINK)
    np.testing.assert_allclose(base.rotation, [1, 0, 0, 0])


def test_model_without_trunk_is_refused():
    spec = mujoco.MjSpec()
    spec.worldbody.add_body(name="box").add_geom(size=[0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match="trunk"):
        FrameTree(spec.compile())
