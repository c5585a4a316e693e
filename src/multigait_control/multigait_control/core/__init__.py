"""ROS-free core: phase, observation, metrics and power accounting, policy files and runner, gait
selection, command profiles; numpy and torch only, no rclpy and no training code."""
