"""``view`` draws the robot from a bag's TF tree and robot description; bags without them are refused."""

import bag_testutil as bt
import mujoco
import numpy as np
import pytest

from multigait_control.bags.types import NS, serialize, typestore
from multigait_control.bags.view import load_frames, main
from multigait_msgs_py import robot, topics
from multigait_sim.frames import FrameTree
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.urdf import urdf_from_model


def _tf_cdr(transforms, t_ns: int) -> bytes:
    T = typestore().types
    msgs = []
    for t in transforms:
        w, x, y, z = (float(v) for v in t.rotation)
        tr = T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](*(float(v) for v in t.translation)),
            rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))
        msgs.append(T["geometry_msgs/msg/TransformStamped"](header=bt.header(t_ns, t.parent),
                                                              child_frame_id=t.child, transform=tr))
    return serialize(T["tf2_msgs/msg/TFMessage"](transforms=msgs), "tf2_msgs/msg/TFMessage")


@pytest.fixture(scope="module")
def model():
    return load_spec().compile()


def _tf_bag(path, model, n=20):
    """A bag of a robot sliding forward 0.1 m per message at random joint angles, and the qpos used."""
    tree, ids = FrameTree(model), RobotIds.from_model(model)
    rng = np.random.default_rng(0)
    qposes, tf = [], []
    for k in range(n):
        qpos = model.qpos0.copy()
        qpos[:3] = [0.1 * k, 0.0, 0.3]
        qpos[ids.qpos_adr] = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER)
        qposes.append(qpos)
        tf.append((k * 20_000_000, _tf_cdr(tree.moving(qpos), k * 20_000_000)))
    desc = serialize(typestore().types["std_msgs/msg/String"](data=urdf_from_model(model)), "std_msgs/msg/String")
    bt.write_topic_bag(path, {topics.TF: tf, topics.TF_STATIC: [(0, _tf_cdr(tree.static(), 0))],
                              topics.ROBOT_DESCRIPTION: [(0, desc)]})
    return qposes


def test_frames_from_a_bag_put_the_feet_where_mujoco_does(tmp_path, model):
    qposes = _tf_bag(tmp_path / "bag", model)
    frames = load_frames(tmp_path / "bag")
    np.testing.assert_allclose(frames.times, 0.02 * np.arange(20))
    data = mujoco.MjData(model)
    for i in (0, 7, 19):
        data.qpos[:] = qposes[i]
        mujoco.mj_kinematics(model, data)
        world = frames.world(i)
        for site in robot.FOOT_SITES:
            s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            np.testing.assert_allclose(world[site][:3, 3], data.site_xpos[s], atol=1e-6)


def test_view_writes_the_figure_at_the_requested_times(tmp_path, model, capsys):
    _tf_bag(tmp_path / "bag", model)
    out = tmp_path / "robot.png"
    assert main([str(tmp_path / "bag"), "-o", str(out), "--times", "0.05", "0.3"]) == 0
    assert out.stat().st_size > 10_000
    assert "drawn at t = 0.04, 0.30 s" in capsys.readouterr().out  # the newest /tf at or before each time


def test_bag_without_tf_is_refused_in_one_line(tmp_path, capsys):
    bt.write_topic_bag(tmp_path / "bag", {topics.CMD_VEL: [(NS, bt.twist(0.5))]})
    assert main([str(tmp_path / "bag"), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("view: error:") and "/tf" in err and not (tmp_path / "x.png").exists()
