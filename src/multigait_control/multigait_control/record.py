"""``python -m multigait_control.record``, as the README and DESIGN.md name it: multigait_control.bags.record."""

from multigait_control.bags.record import main

if __name__ == "__main__":
    raise SystemExit(main())
