"""Test set-up: the project's environment, a private ROS domain per test process, discovery on
localhost only."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from multigait_control.core.process_env import reexec_in_project_env
from multigait_control.core.ros_domain import process_domain

# pytest started by another venv's Python: restart it in this venv's environment, which every
# process a test starts (they copy os.environ) then inherits.
reexec_in_project_env()
# One domain per pytest process, held for its life, so that parallel runs never hear each other
# (the stacks and demos a test starts inherit it).
os.environ["ROS_DOMAIN_ID"] = str(process_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
sys.path.insert(0, str(Path(__file__).parent))

REPO = Path(__file__).resolve().parents[1]
