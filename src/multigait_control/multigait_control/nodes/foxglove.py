"""The ``foxglove`` node: a live Foxglove view of the running stack (foxglove-sdk WebSocket server).

    python -m multigait_control.foxglove [--ros-args -p port:=8765 -p host:=127.0.0.1]
    # then open https://app.foxglove.dev (or Foxglove desktop), "Open connection",
    # ws://localhost:8765, and import config/foxglove/multigait.json as the layout

What it serves:
    * every stack topic (topics.TOPIC_TYPES) whose message type is installed, relayed as it
      arrives: the CDR bytes untouched, with the ``ros2msg`` schema of its type, so Foxglove
      decodes them as it decodes a ROS 2 bag (the 3D panel draws the robot from
      /robot_description and /tf, /tf_static; plots address fields as in ROS);
    * ``/multigait/status`` (JSON, core.live_view.SNAPSHOT_SCHEMA) at ``status_rate``: the
      command and measured speed, one-second CoT, gait weights and frequency, foot phases,
      swing and contact flags, and warnings, decoded once here so that panels plot names.
    Message times are sim time (the header stamp; the newest stamp seen for messages without
    one) and the server broadcasts the sim time as its clock, so Foxglove's time axis and TF
    lookups agree with the stack's ``use_sim_time``.

Parameters:
    host          interface to listen on (default 127.0.0.1: this machine only)
    port          TCP port (default 8765, Foxglove's; 0 picks a free one, logged at start)
    status_rate   /multigait/status rate in Hz (default 10)
"""

from __future__ import annotations

import json
import time

from multigait_control.core.live_view import SNAPSHOT_SCHEMA, LiveView
from multigait_msgs_py import topics
from multigait_msgs_py.codec import (
    CONTACT_SEGMENTS,
    PHASE_SEGMENTS,
    CodecError,
    gait_command_from_msg,
    labelled_from_msg,
)
from multigait_msgs_py.rosutil import require, run_node, stamp_to_sec
from multigait_msgs_py.schemas import MessageTypeMissing, cdr_stamp_ns, message_class, ros2msg

STATUS_TOPIC = "/multigait/status"


class FoxgloveBridge:
    """Raw subscriptions relayed to foxglove channels, and the decoded status channel."""

    def __init__(self, node, params: dict):
        import foxglove

        require(params, positive=("status_rate",), non_negative=("port",))
        self.node, self.log = node, node.get_logger()
        self.view = LiveView()
        self.sim_ns = 0
        self.relayed = 0
        self.ctx = foxglove.Context()
        # Latched (transient-local) topics were sent once, perhaps before a viewer connected:
        # the newest message of each is sent again when a viewer subscribes to it.
        self.latched: dict[str, tuple[bytes, int]] = {}
        bridge = self

        class Listener(foxglove.ServerListener):
            def on_subscribe(self, client, channel) -> None:
                last = bridge.latched.get(channel.topic)
                if last is not None:
                    bridge.channels[channel.topic].log(last[0], log_time=last[1])

        try:
            self.server = foxglove.start_server(name="multigait", host=params["host"], port=int(params["port"]),
                                                capabilities=[foxglove.Capability.Time],
                                                server_listener=Listener(), context=self.ctx)
        except RuntimeError as exc:  # the port is taken, the host is not this machine's, ...
            raise ValueError(f"cannot serve on {params['host']}:{params['port']}: {exc}") from None
        self.channels, self.skipped = {}, []
        for topic, msgtype in topics.TOPIC_TYPES.items():
            try:
                cls = message_class(msgtype)
            except MessageTypeMissing:
                self.skipped.append(f"{topic} ({msgtype} not installed)")
                continue
            schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=ros2msg(msgtype).encode())
            self.channels[topic] = foxglove.Channel(topic, message_encoding="cdr", schema=schema, context=self.ctx)
            node.create_subscription(cls, topic, self._relay(topic, cls), topics.nominal_qos(topic, 50), raw=True)
        self.status_channel = foxglove.Channel(STATUS_TOPIC, schema=SNAPSHOT_SCHEMA, message_encoding="json",
                                               context=self.ctx)
        node.create_timer(1.0 / params["status_rate"], self._publish_status)
        self.log.info(f"foxglove: serving {len(self.channels) + 1} channels on "
                      f"ws://{params['host']}:{self.server.port}")
        if self.skipped:
            self.log.warn("foxglove: not relayed: " + ", ".join(self.skipped))

    def _relay(self, topic: str, cls):
        from rclpy.serialization import deserialize_message

        decode = {
            topics.ODOM: self._on_odom, topics.JOINT_STATES: self._on_joint_states,
            topics.CMD_VEL: self._on_cmd_vel, topics.GAIT_COMMAND: self._on_gait,
            topics.GAIT_PHASE: self._on_phase, topics.FOOT_CONTACTS: self._on_contacts,
            topics.DIAGNOSTICS: self._on_diagnostics,
        }.get(topic)
        channel = self.channels[topic]
        # The stack's stamped types (and Clock) start with a Header or a Time.
        stamped = hasattr(cls, "header") or topic == topics.CLOCK
        latched = topics.nominal_qos(topic, 1).durability == topics.latched_qos().durability

        def on_message(data: bytes) -> None:
            if stamped and len(data) >= 12:
                self.sim_ns = max(self.sim_ns, cdr_stamp_ns(data))
            if decode is not None:
                try:
                    decode(deserialize_message(data, cls))
                except (CodecError, ValueError, IndexError) as exc:
                    self.log.warn(f"foxglove: {topic}: {exc}", throttle_duration_sec=10.0)
            if latched:
                self.latched[topic] = (bytes(data), self.sim_ns)
            channel.log(bytes(data), log_time=self.sim_ns)
            self.relayed += 1

        return on_message

    # ----------------------------------------------------------- decoded streams
    def _on_odom(self, m) -> None:
        v, w = m.twist.twist.linear, m.twist.twist.angular
        self.view.on_odom(stamp_to_sec(m.header.stamp), (v.x, v.y, v.z), (w.x, w.y, w.z),
                          m.pose.pose.position.z, time.monotonic())

    def _on_joint_states(self, m) -> None:
        self.view.on_joint_states(stamp_to_sec(m.header.stamp), m.velocity, m.effort)

    def _on_cmd_vel(self, m) -> None:
        self.view.on_cmd_vel(m.linear.x, m.angular.z)

    def _on_gait(self, m) -> None:
        c = gait_command_from_msg(m)
        self.view.on_gait(c.weights, c.active_gait, c.frequency)

    def _on_phase(self, m) -> None:
        seg = labelled_from_msg(m, PHASE_SEGMENTS)
        self.view.on_phase(seg["phase"], seg["swing"])

    def _on_contacts(self, m) -> None:
        self.view.on_contacts(labelled_from_msg(m, CONTACT_SEGMENTS)["contact"])

    def _on_diagnostics(self, m) -> None:
        for st in m.status:
            self.view.on_diagnostic(st.name, st.message, {kv.key: kv.value for kv in st.values})

    def _publish_status(self) -> None:
        self.status_channel.log(json.dumps(self.view.snapshot(time.monotonic())), log_time=self.sim_ns)
        self.server.broadcast_time(self.sim_ns)

    def stop(self) -> None:
        self.server.stop()


PARAMS = {"host": "127.0.0.1", "port": 8765, "status_rate": 10.0}


def main() -> int:
    return run_node("foxglove", FoxgloveBridge, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
