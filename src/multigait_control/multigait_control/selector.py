"""``python -m multigait_control.selector``, as the README and DESIGN.md name it: multigait_control.nodes.selector."""

from multigait_control.nodes.selector import main

if __name__ == "__main__":
    raise SystemExit(main())
