#!/usr/bin/env bash
# Idempotent set-up: .venv/ at the repo root, torch==2.13.0 first (the CPU build on this
# machine's disk; any other pin would pull a multi-GB CUDA build), then the pinned
# requirements, then the three packages (editable, so models/ and policies/ resolve).
# A stamp file records what was installed; an unchanged tree is a no-op.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
source scripts/project_env.sh
stamp=.venv/.multigait-setup
want=$(cat requirements.txt src/*/setup.py scripts/build_tf2_msgs.py | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && .venv/bin/python -c "import torch, mujoco, rclpy, tf2_msgs, multigait_control" 2>/dev/null; then
  exit 0
fi
echo "setup: creating/updating .venv (torch 2.13.0, ROS 2 Jazzy rclpy wheels, MuJoCo, rsl-rl-lib)..."
[ -x .venv/bin/python ] || "$PY" -m venv .venv
pip() { .venv/bin/python -m pip --disable-pip-version-check -q "$@" 2>&1 | grep -v "^WARNING: Location" || true; }
pip install torch==2.13.0
pip install -r requirements.txt
pip install --no-deps -e src/multigait_msgs_py -e src/multigait_sim -e src/multigait_control
# tf2_msgs (for /tf) is not on PyPI: generated and compiled here from its one-line definition
# with the rosidl generators of the wheels (scripts/build_tf2_msgs.py; a no-op where it exists).
source scripts/project_env.sh  # the wheels' ros_*.libs exist now
.venv/bin/python scripts/build_tf2_msgs.py | grep -v "^Reading input\|^Writing output" || true
.venv/bin/python -c "import torch, mujoco, rclpy, rsl_rl, rosbags, tf2_msgs.msg, multigait_control" \
  || { echo "setup: the environment is incomplete (see the pip output above)" >&2; exit 1; }
echo "$want" > "$stamp"
echo "setup: done"
