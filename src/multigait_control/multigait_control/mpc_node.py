"""``python -m multigait_control.mpc_node``: the convex-MPC node, multigait_control.nodes.mpc.

(``multigait_control.mpc`` is the ROS-free controller package, so the short path is ``mpc_node``.)"""

from multigait_control.nodes.mpc import main

if __name__ == "__main__":
    raise SystemExit(main())
