"""Topic names and QoS profiles of the multigait stack (DESIGN.md)."""

from __future__ import annotations

CMD_VEL = "/cmd_vel"
JOINT_STATES = "/joint_states"
JOINT_COMMAND = "/joint_command"
IMU = "/imu"
ODOM = "/odom"
FOOT_CONTACTS = "/foot_contacts"
HEIGHT_MAP = "/height_map"
GAIT_COMMAND = "/gait_command"
GAIT_PHASE = "/gait_phase"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
#: Beyond DESIGN.md: the velocity command the policy node put in each tick's observation
#: (stamp = the tick's sim time), so a recorded run can be re-driven exactly.
CMD_VEL_APPLIED = "/cmd_vel_applied"
#: Beyond DESIGN.md: a velocity command for the policy tick at its stamp (sim time). Once
#: one arrives, the policy node follows this stream instead of /cmd_vel (replay --exact).
CMD_VEL_STAMPED = "/cmd_vel_stamped"
#: Beyond DESIGN.md, for viewers (RViz, Foxglove): the TF tree of REP-105 as
#: robot_state_publisher would send it (odom -> base_link -> joints on /tf, the feet on
#: /tf_static) and the URDF of the simulated model, all from the sim node.
TF = "/tf"
TF_STATIC = "/tf_static"
ROBOT_DESCRIPTION = "/robot_description"

#: Message type of every topic, as rosbag2 names it.
TOPIC_TYPES: dict[str, str] = {
    CMD_VEL: "geometry_msgs/msg/Twist",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    JOINT_COMMAND: "sensor_msgs/msg/JointState",
    IMU: "sensor_msgs/msg/Imu",
    ODOM: "nav_msgs/msg/Odometry",
    FOOT_CONTACTS: "std_msgs/msg/Float32MultiArray",
    HEIGHT_MAP: "std_msgs/msg/Float32MultiArray",
    GAIT_COMMAND: "std_msgs/msg/Float32MultiArray",
    GAIT_PHASE: "std_msgs/msg/Float32MultiArray",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    CLOCK: "rosgraph_msgs/msg/Clock",
    CMD_VEL_APPLIED: "geometry_msgs/msg/TwistStamped",
    CMD_VEL_STAMPED: "geometry_msgs/msg/TwistStamped",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
}


#: History depth of the sim's stream publishers (sensors and /clock). A reliable keep-last writer
#: overwrites its oldest sample when the history is full, acknowledged or not, so a reader left
#: unscheduled for longer than the history lasts (the recorder on a loaded machine) loses samples
#: for good. 1000 are 2 s of /joint_states at 500 Hz; subscribers keep their own, shorter queues.
PUBLISHER_DEPTH = 1000


def sensor_qos(depth: int = 50):
    """Reliable, volatile, keep-last: the stack's high-rate streams (nothing may be dropped in lock-step)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)


def command_qos(depth: int = 10):
    """Reliable keep-last for commands (/cmd_vel, /gait_command, /joint_command)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)


def clock_qos(depth: int = 10):
    """/clock: reliable keep-last."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def gait_qos(depth: int = 5):
    """/gait_command: reliable and transient-local, so a policy node that starts (or
    matches) after the selector's last tick still receives the gait in force."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def tf_qos(depth: int = 100):
    """/tf: reliable, volatile, keep-last 100 (tf2's own publisher profile)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)


def latched_qos(depth: int = 1):
    """/tf_static and /robot_description: reliable, transient-local, keep-last 1 (tf2's static
    profile and robot_state_publisher's), so a viewer that starts later still gets them."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def nominal_qos(topic: str, depth: int):
    """The QoS a subscriber of ``topic`` should use: the reliability, durability and history of the
    stack's publisher of it (rclpy's default for others, e.g. /diagnostics), with ``depth``."""
    from rclpy.qos import QoSProfile

    nominal = {
        JOINT_STATES: sensor_qos, IMU: sensor_qos, ODOM: sensor_qos, FOOT_CONTACTS: sensor_qos,
        HEIGHT_MAP: sensor_qos, GAIT_PHASE: sensor_qos, CMD_VEL: command_qos, JOINT_COMMAND: command_qos,
        CMD_VEL_APPLIED: command_qos, CMD_VEL_STAMPED: command_qos, GAIT_COMMAND: gait_qos, CLOCK: clock_qos,
        TF: tf_qos, TF_STATIC: latched_qos, ROBOT_DESCRIPTION: latched_qos,
    }.get(topic)
    base = nominal() if nominal is not None else QoSProfile(depth=10)
    return QoSProfile(depth=depth, reliability=base.reliability, durability=base.durability, history=base.history)
