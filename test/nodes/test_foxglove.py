"""The Foxglove bridge serves the running stack: a WebSocket client (Foxglove's protocol) subscribes
and receives TF, joint states, the latched URDF and the decoded status, with sensible content."""

import asyncio
import json
import signal
import socket
import struct
import time

import bag_testutil as bt
import numpy as np
import pytest

from multigait_control.core.live_view import LiveView
from multigait_msgs_py import robot, topics
from multigait_msgs_py.schemas import typestore

websockets = pytest.importorskip("websockets")
pytest.importorskip("foxglove")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _collect(port: int, seconds: float):
    """Connect as Foxglove does, subscribe to every channel, return ({topic: channel}, {topic: [payload]})."""
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"]) as ws:
        channels, got = {}, {}
        loop = asyncio.get_running_loop()
        t_end = loop.time() + seconds
        while loop.time() < t_end:
            try:
                m = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                continue
            if isinstance(m, str):
                j = json.loads(m)
                if j["op"] == "advertise":
                    new = {c["id"]: c for c in j["channels"]}
                    channels.update(new)
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": cid, "channelId": cid} for cid in new]}))
            elif m[0] == 1:  # message data: opcode, subscription id (u32), log time (u64), payload
                sid, _ = struct.unpack_from("<IQ", m, 1)
                got.setdefault(channels[sid]["topic"], []).append(m[13:])
        return {c["topic"]: c for c in channels.values()}, got


@pytest.mark.ros
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_bridge_serves_tf_joint_states_description_and_status():
    from geometry_msgs.msg import Twist

    port = _free_port()
    ros = bt.RosSide("foxglove_probe")
    try:
        sim = bt.start(["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=realtime"])
        bridge = bt.start(["-m", "multigait_control.foxglove", "--ros-args", "-p", f"port:={port}"])
        bt.wait_for_line(bridge, f"ws://127.0.0.1:{port}")
        cmd = ros.node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
        msg = Twist()
        msg.linear.x = 0.4
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:  # until the bridge has matched and heard it
            cmd.publish(msg)
            ros.spin_for(0.1)
        channels, got = asyncio.run(_collect(port, 3.0))
        bt.stop(bridge, signal.SIGINT)
        bt.stop(sim, signal.SIGINT)
    finally:
        ros.close()
    assert channels[topics.TF]["encoding"] == "cdr" and channels[topics.TF]["schemaEncoding"] == "ros2msg"
    assert channels[topics.TF]["schemaName"] == "tf2_msgs/msg/TFMessage"
    ts = typestore()
    tf = [ts.deserialize_cdr(p, "tf2_msgs/msg/TFMessage") for p in got[topics.TF]]
    assert len(tf) > 50  # 50 Hz for about 3 s
    frames = {t.child_frame_id: t for t in tf[-1].transforms}
    assert len(frames) == 13 and frames["base_link"].header.frame_id == "odom"
    assert 0.2 < frames["base_link"].transform.translation.z < 0.4  # standing
    js = [ts.deserialize_cdr(p, "sensor_msgs/msg/JointState") for p in got[topics.JOINT_STATES]]
    assert len(js) > 200 and list(js[-1].name) == list(robot.JOINT_NAMES)
    assert np.all(np.isfinite(js[-1].position)) and np.all(np.abs(js[-1].velocity) < 5.0)
    # latched topics arrive though they were sent before the client connected
    urdf = ts.deserialize_cdr(got[topics.ROBOT_DESCRIPTION][-1], "std_msgs/msg/String").data
    assert "<robot" in urdf and 'name="FR_calf_joint"' in urdf
    feet = ts.deserialize_cdr(got[topics.TF_STATIC][-1], "tf2_msgs/msg/TFMessage")
    assert sorted(t.child_frame_id for t in feet.transforms) == sorted(robot.FOOT_SITES)
    status = [json.loads(p) for p in got["/multigait/status"]]
    assert len(status) >= 20  # 10 Hz
    last = status[-1]
    assert last["vx_cmd"] == pytest.approx(0.4)
    assert abs(last["vx"]) < 0.2 and 0.2 < last["height"] < 0.4 and last["contact"] == [1.0] * 4
    assert last["warnings"] == []


def test_live_view_snapshot_decodes_streams_and_warns():
    view = LiveView(window=1.0, stale_after=0.5)
    snap = view.snapshot(wall=0.0)
    assert snap["vx"] is None and snap["cot_1s"] is None and snap["warnings"] == ["WAITING for /odom"]
    view.on_cmd_vel(0.6, 0.1)
    view.on_gait([0.0, 1.0, 0.0], "trot", 2.0)
    for k in range(60):
        t = 0.02 * k
        view.on_odom(t, (0.5, 0.0, 0.0), (0.0, 0.0, 0.05), 0.3, wall=t)
        view.on_joint_states(t, np.full(12, 1.0), np.full(12, 2.0))  # 24 W
    snap = view.snapshot(wall=1.2)
    assert snap["vx_cmd"] == 0.6 and snap["wz"] == 0.05 and snap["vx_1s"] == pytest.approx(0.5)
    assert snap["power_w"] == pytest.approx(24.0)
    assert snap["cot_1s"] == pytest.approx(24.0 / (robot.NOMINAL_MASS * 9.81 * 0.5), rel=1e-3)
    assert snap["gait"] == "trot" and snap["weights"] == {"walk": 0.0, "trot": 1.0, "gallop": 0.0}
    json.dumps(snap)  # serialisable
    assert any("STALE" in w for w in view.snapshot(wall=3.0)["warnings"])


def test_layout_plots_fields_that_the_stack_serves():
    """Every plotted path names a stack topic (a ROS field) or a field of the bridge's status record."""
    from conftest import REPO

    from multigait_control.core.live_view import SNAPSHOT_SCHEMA
    from multigait_control.nodes.foxglove import STATUS_TOPIC

    layout = json.loads((REPO / "src/multigait_control/config/foxglove/multigait.json").read_text())
    panels = layout["configById"]
    assert any(k.startswith("3D!") for k in panels)
    assert panels["3D!robot"]["followTf"] == "base_link"
    assert panels["3D!robot"]["topics"][topics.ROBOT_DESCRIPTION]["visible"]
    ts = typestore()
    for cfg in panels.values():
        for p in cfg.get("paths", []):
            topic, _, field = p["value"].partition(".")
            if topic == STATUS_TOPIC:
                assert field.split(".")[0].split("[")[0] in SNAPSHOT_SCHEMA["properties"], p
                continue
            assert topic in topics.TOPIC_TYPES, p
            fielddefs = ts.fielddefs[topics.TOPIC_TYPES[topic]][1]
            assert field.split(".")[0].split("[")[0] in [f[0] for f in fielddefs], p

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)


@pytest.mark.ros
def test_a_taken_port_gives_one_fatal_line_and_exit_2():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = bt.run_cli(["-m", "multigait_control.foxglove", "--ros-args", "-p", f"port:={port}"], timeout=60)
    out = r.stdout + r.stderr
    assert r.returncode == 2, out
    assert "[FATAL]" in out and "cannot serve" in out and "Traceback" not in out
