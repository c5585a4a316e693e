"""``python -m multigait_control.teleop``, as the README and DESIGN.md name it: multigait_control.nodes.teleop."""

from multigait_control.nodes.teleop import main

if __name__ == "__main__":
    raise SystemExit(main())
