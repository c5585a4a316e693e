"""The one place that finds the repository, its trained policies and its results."""

from __future__ import annotations

from pathlib import Path

#: Repository root of a source checkout (src/multigait_control/multigait_control/core/paths.py).
REPO = Path(__file__).resolve().parents[4]


def policy_dir() -> Path:
    """Folder of the trained policies: the checkout's policies/, else the colcon share."""
    repo = REPO / "policies"
    if repo.exists():
        return repo
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("multigait_control")) / "policies"
    except Exception:  # noqa: BLE001 - any failure means "not installed with colcon"
        return repo


def policy_file(gait: str) -> Path:
    """policies/<gait>.pt of the trained policy folder."""
    return policy_dir() / f"{gait}.pt"
