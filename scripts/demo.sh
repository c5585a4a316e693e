#!/usr/bin/env bash
# Set up (if needed) and run the headless demo: lock-step stack, learned selector (else the FSM),
# speed ramp, summary + plots.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/project_env.sh
exec .venv/bin/python -m multigait_control.demo "$@"
