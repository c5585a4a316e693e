"""The one place that finds the repository, its trained policies and its results."""

from __future__ import annotations

from pathlib import Path

#: Repository root of a source checkout (src/multigait_control/multigait_control/core/paths.py).
REPO = Path(__file__).resolve().parents[4]


def _checkout_or_share(in_checkout: Path, in_share: str) -> Path:
    """``in_checkout`` when this is a source checkout, else ``in_share`` under the colcon
    install's share/multigait_control (``in_checkout`` again when neither exists)."""
    if in_checkout.exists():
        return in_checkout
    try:
        from ament_index_python.packages import get_package_share_directory

        shared = Path(get_package_share_directory("multigait_control")) / in_share
        return shared if shared.exists() else in_checkout
    except Exception:  # noqa: BLE001 - any failure means "not installed with colcon"
        return in_checkout


def policy_dir() -> Path:
    """Folder of the trained policies: the checkout's policies/, else the colcon share's."""
    return _checkout_or_share(REPO / "policies", "policies")


def config_dir() -> Path:
    """The package's config folder (training YAMLs, profiles), in the checkout or the share."""
    return _checkout_or_share(REPO / "src" / "multigait_control" / "config", "config")


def profile_dir() -> Path:
    """Folder of the named command profiles (config/profiles), in the checkout or the share."""
    return config_dir() / "profiles"


def policy_file(gait: str) -> Path:
    """policies/<gait>.pt of the trained policy folder."""
    return policy_dir() / f"{gait}.pt"
