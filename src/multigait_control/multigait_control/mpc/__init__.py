"""The convex-MPC baseline (di Carlo et al. 2018), ROS-free: config, model, QP, gait, controller, rollout."""
