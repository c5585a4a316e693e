"""The sim node publishes the TF tree (/tf at its rate, /tf_static latched) and the URDF on
/robot_description, consistent with each other and with the standing robot."""

import io
import signal

import bag_testutil as bt
import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from multigait_msgs_py import robot, topics

pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]
tf2_msgs = pytest.importorskip("tf2_msgs.msg")


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def _pose(tf):
    import mujoco

    r = tf.transform.rotation
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.array([r.w, r.x, r.y, r.z]))
    pose = np.eye(4)
    pose[:3, :3] = rot.reshape(3, 3)
    t = tf.transform.translation
    pose[:3, 3] = [t.x, t.y, t.z]
    return pose


def test_sim_node_publishes_tf_tree_and_robot_description():
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    yourdfpy = pytest.importorskip("yourdfpy")
    ros = bt.RosSide("tf_probe")
    try:
        sim = bt.start(["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=realtime", "-p", "tf_rate:=100.0"])
        tf = ros.probe(topics.TF, TFMessage, topics.tf_qos(1000))
        # conditions, not fixed windows: a loaded machine may take seconds to start the sim
        ros.spin_for(60.0, until=lambda: len(tf) > 60)
        # late subscribers, joining after the sim has published, still get the latched topics
        static = ros.probe(topics.TF_STATIC, TFMessage, topics.latched_qos())
        desc = ros.probe(topics.ROBOT_DESCRIPTION, String, topics.latched_qos())
        ros.spin_for(30.0, until=lambda: static and desc)
        ros.spin_for(0.5)  # and only once
        bt.stop(sim, signal.SIGINT)
    finally:
        ros.close()
    assert len(static) == 1 and len(desc) == 1
    msgs = [deserialize_message(d, TFMessage) for *_, d in tf]
    stamps = [m.transforms[0].header.stamp.sec + 1e-9 * m.transforms[0].header.stamp.nanosec for m in msgs]
    assert len(msgs) > 50
    np.testing.assert_allclose(np.diff(stamps), 0.01, atol=1e-6)  # 100 Hz of sim time, none skipped
    last = msgs[-1]
    assert len(last.transforms) == 13
    assert all(t.header.stamp == last.transforms[0].header.stamp for t in last.transforms)
    feet = deserialize_message(static[0][2], TFMessage)
    assert sorted(t.child_frame_id for t in feet.transforms) == sorted(robot.FOOT_SITES)
    world = {"odom": np.eye(4)}
    for t in list(last.transforms) + list(feet.transforms):
        world[t.child_frame_id] = world[t.header.frame_id] @ _pose(t)
    assert 0.2 < world["base_link"][2, 3] < 0.4  # standing on the PD's nominal pose
    for foot in robot.FOOT_SITES:
        assert -0.01 < world[foot][2, 3] < 0.05, foot  # on the ground
    urdf_text = deserialize_message(desc[0][2], String).data
    urdf = yourdfpy.URDF.load(io.BytesIO(urdf_text.encode()), load_meshes=False, build_scene_graph=False,
                              build_collision_scene_graph=False, load_collision_meshes=False)
    assert set(world) - {"odom"} == set(urdf.link_map)
    assert {(t.header.frame_id, t.child_frame_id) for t in last.transforms[1:]} == {
        (j.parent, j.child) for j in urdf.joint_map.values() if j.type == "revolute"}
