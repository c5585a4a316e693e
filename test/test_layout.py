"""The layout's size rule: no module over 600 lines (the import rules run as lint-imports in the test command)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAX_LINES = 600


def test_no_module_over_600_lines():
    long = {str(p.relative_to(REPO)): n for p in sorted((REPO / "src").rglob("*.py"))
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_old_module_paths_are_aliases_of_the_new_ones():
    """``python -m multigait_control.<name>`` (README, DESIGN.md) keeps working after the move."""
    import importlib

    aliases = {"policy": "nodes.policy", "selector": "nodes.selector", "teleop": "nodes.teleop",
               "foxglove": "nodes.foxglove",
               "profile": "nodes.profile", "bringup": "stack.bringup", "demo": "stack.demo",
               "benchmark": "stack.runtime_benchmark", "soak": "stack.soak", "record": "bags.record",
               "replay": "bags.replay", "analyze": "bags.analyze"}
    for old, new in aliases.items():
        a = importlib.import_module(f"multigait_control.{old}")
        b = importlib.import_module(f"multigait_control.{new}")
        assert a.main is b.main, old


def test_renamed_classes_keep_their_old_names():
    """Runs started before the rename resume through train.py, which builds the trainer by class."""
    from multigait_control.training import runner

    assert runner.Runner is runner.PPOTrainer


def test_paths_find_the_checkout():
    from multigait_control.core import paths

    assert paths.REPO == REPO
    assert paths.policy_file("trot") == REPO / "policies" / "trot.pt"
