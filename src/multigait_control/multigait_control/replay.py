"""``python -m multigait_control.replay``, as the README and DESIGN.md name it: multigait_control.bags.replay."""

from multigait_control.bags.replay import main

if __name__ == "__main__":
    raise SystemExit(main())
