"""``python -m multigait_control.analyze``, as the README and DESIGN.md name it: multigait_control.bags.analyze."""

from multigait_control.bags.analyze import main

if __name__ == "__main__":
    raise SystemExit(main())
