"""``python -m multigait_control.benchmark``, as the README and DESIGN.md name it: multigait_control.stack.benchmark."""

from multigait_control.stack.benchmark import main

if __name__ == "__main__":
    raise SystemExit(main())
