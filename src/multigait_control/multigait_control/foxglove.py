"""``python -m multigait_control.foxglove``: the live Foxglove view, multigait_control.nodes.foxglove."""

from multigait_control.nodes.foxglove import main

if __name__ == "__main__":
    raise SystemExit(main())
