"""``python -m multigait_control.policy``, as the README and DESIGN.md name it: multigait_control.nodes.policy."""

from multigait_control.nodes.policy import main

if __name__ == "__main__":
    raise SystemExit(main())
