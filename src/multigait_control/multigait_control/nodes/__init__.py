"""ROS 2 nodes: thin shells that convert messages, own timers and publish; the logic is in multigait_control.core."""
