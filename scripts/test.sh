#!/usr/bin/env bash
# Set up (if needed) and run the whole test suite: lint, import rules, then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/project_env.sh
.venv/bin/ruff check .
.venv/bin/lint-imports --no-cache   # the architecture's import rules (.importlinter, README "Layout")
exec .venv/bin/python -m pytest -q "$@"
