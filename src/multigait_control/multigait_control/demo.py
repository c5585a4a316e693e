"""``python -m multigait_control.demo``, as the README and DESIGN.md name it: multigait_control.stack.demo."""

from multigait_control.stack.demo import main

if __name__ == "__main__":
    raise SystemExit(main())
