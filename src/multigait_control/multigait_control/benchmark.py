"""``python -m multigait_control.benchmark`` (README, DESIGN.md): multigait_control.stack.runtime_benchmark."""

from multigait_control.stack.runtime_benchmark import main

if __name__ == "__main__":
    raise SystemExit(main())
