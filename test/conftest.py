"""Test set-up: a private ROS domain per test process, discovery on localhost only."""

from __future__ import annotations

import os
import sys
from pathlib import Path

# One domain per pytest process so that parallel runs never hear each other.
os.environ["ROS_DOMAIN_ID"] = str(10 + os.getpid() % 80)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
sys.path.insert(0, str(Path(__file__).parent))

REPO = Path(__file__).resolve().parents[1]
