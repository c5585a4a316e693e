"""``python -m multigait_control.profile``, as the README and DESIGN.md name it: multigait_control.nodes.profile."""

from multigait_control.nodes.profile import main

if __name__ == "__main__":
    raise SystemExit(main())
