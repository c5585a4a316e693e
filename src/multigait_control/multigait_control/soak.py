"""``python -m multigait_control.soak``: the real-time soak run, multigait_control.stack.soak."""

from multigait_control.stack.soak import main

if __name__ == "__main__":
    raise SystemExit(main())
