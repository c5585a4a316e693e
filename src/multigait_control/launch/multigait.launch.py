"""ROS 2 launch file: sim, policy and selector (for ROS 2 Jazzy machines with launch_ros).

    ros2 launch multigait_control multigait.launch.py mode:=lockstep selector:=fsm
    ros2 launch multigait_control multigait.launch.py rviz:=true foxglove:=true   # with viewers
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from multigait_control.stack.config import StackConfig


def generate_launch_description():
    # The arguments and their defaults are StackConfig's, the one source bring-up's flags use too.
    args = StackConfig.launch_arguments()
    cfg = {k: LaunchConfiguration(k) for k in args}
    lockstep = PythonExpression(["'", cfg["mode"], "' == 'lockstep'"])
    viewers = [
        DeclareLaunchArgument("rviz", default_value="false", description="start RViz2 with config/rviz/multigait.rviz"),
        DeclareLaunchArgument("foxglove", default_value="false",
                              description="start the Foxglove bridge (ws://127.0.0.1:8765)"),
        Node(package="rviz2", executable="rviz2", name="rviz2", output="screen",
             condition=IfCondition(LaunchConfiguration("rviz")),
             arguments=["-d", PathJoinSubstitution([FindPackageShare("multigait_control"), "config", "rviz",
                                                    "multigait.rviz"])],
             parameters=[{"use_sim_time": True}]),
        Node(package="multigait_control", executable="foxglove", name="foxglove", output="screen",
             condition=IfCondition(LaunchConfiguration("foxglove"))),
    ]
    return LaunchDescription(
        viewers
        + [DeclareLaunchArgument(k, default_value=v) for k, v in args.items()]
        + [
            Node(package="multigait_sim", executable="sim", name="sim", output="screen",
                 parameters=[{"mode": cfg["mode"], "terrain": cfg["terrain"], "seed": cfg["seed"],
                              "init_noise": cfg["init_noise"],
                              "joint_state_rate": cfg["joint_state_rate"]}]),
            Node(package="multigait_control", executable="policy", name="policy", output="screen",
                 parameters=[{"use_sim_time": True, "policy_dir": cfg["policy_dir"], "lockstep": lockstep,
                              "cmd_accel": cfg["cmd_accel"], "switch_blend_s": cfg["switch_blend_s"]}]),
            Node(package="multigait_control", executable="selector", name="selector", output="screen",
                 condition=UnlessCondition(PythonExpression(["'", cfg["selector"], "' == 'none'"])),
                 parameters=[{"use_sim_time": True, "mode": cfg["selector"], "gait": cfg["gait"],
                              "frequency": cfg["frequency"], "lockstep": lockstep,
                              "policy_dir": cfg["policy_dir"], "cmd_accel": cfg["cmd_accel"]}]),
        ]
    )
