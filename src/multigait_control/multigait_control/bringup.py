"""``python -m multigait_control.bringup``, as the README and DESIGN.md name it: multigait_control.stack.bringup."""

from multigait_control.stack.bringup import main

if __name__ == "__main__":
    raise SystemExit(main())
