"""ROS 2 launch file: sim, policy and selector (for ROS 2 Jazzy machines with launch_ros).

    ros2 launch multigait_control multigait.launch.py mode:=lockstep selector:=fsm
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

from multigait_control.stack.config import StackConfig


def generate_launch_description():
    # The arguments and their defaults are StackConfig's, the one source bring-up's flags use too.
    args = StackConfig.launch_arguments()
    cfg = {k: LaunchConfiguration(k) for k in args}
    lockstep = PythonExpression(["'", cfg["mode"], "' == 'lockstep'"])
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=v) for k, v in args.items()]
        + [
            Node(package="multigait_sim", executable="sim", name="sim", output="screen",
                 parameters=[{"mode": cfg["mode"], "terrain": cfg["terrain"], "seed": cfg["seed"],
                              "joint_state_rate": cfg["joint_state_rate"]}]),
            Node(package="multigait_control", executable="policy", name="policy", output="screen",
                 parameters=[{"use_sim_time": True, "policy_dir": cfg["policy_dir"], "lockstep": lockstep}]),
            Node(package="multigait_control", executable="selector", name="selector", output="screen",
                 condition=UnlessCondition(PythonExpression(["'", cfg["selector"], "' == 'none'"])),
                 parameters=[{"use_sim_time": True, "mode": cfg["selector"], "gait": cfg["gait"],
                              "frequency": cfg["frequency"], "lockstep": lockstep,
                              "policy_dir": cfg["policy_dir"]}]),
        ]
    )
