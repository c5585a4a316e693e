"""``train selector``: trains, checkpoints, resumes and exports (a tiny run over the committed policies)."""

import json

from multigait_control.core.paths import policy_dir
from multigait_control.core.selection import LearnedSelector
from multigait_control.training import selector_runner, train


def test_train_selector_checkpoints_resumes_and_exports(tmp_path):
    run = tmp_path / "run"
    small = ["--set", "env.num_envs=4", "--set", "env.nthread=1", "--set", "runner.num_steps_per_env=2",
             "--set", "env.curriculum=false", "--torch-threads", "1"]
    out = tmp_path / "selector.pt"
    assert train.main(["selector", "--run-dir", str(run), "--iterations", "1", *small]) == 0
    assert json.loads((run / "record.json").read_text())["iterations"] == 1
    assert train.main(["selector", "--run-dir", str(run), "--iterations", "2", "--export", "--out", str(out),
                       *small]) == 0
    record = json.loads((run / "record.json").read_text())
    assert record["iterations"] == 2 and record["steps"] == 2 * 4 * 2
    header = (run / "curve.csv").read_text().splitlines()[0].split(",")
    assert {f"selector_reward_{t}" for t in ("tracking", "survival", "decision", "safety", "cot")} <= set(header)
    sel = LearnedSelector(out)
    assert sel.gait_policy_mismatch(policy_dir()) == ""
    assert sel.metadata["training"]["iterations"] == 2
    again = tmp_path / "again.pt"
    assert selector_runner.main(["--run-dir", str(run), "--out", str(again)]) == 0
    assert LearnedSelector(again).metadata["training"]["config"]["env"]["num_envs"] == 4


def test_warm_start_runs_once_on_a_fresh_run_and_is_recorded(tmp_path):
    run = tmp_path / "run"
    small = ["--set", "env.num_envs=4", "--set", "env.nthread=1", "--set", "runner.num_steps_per_env=2",
             "--set", "env.curriculum=false", "--torch-threads", "1",
             "--set", "warm_start.steps=3", "--set", "warm_start.epochs=2"]
    assert train.main(["selector", "--run-dir", str(run), "--iterations", "1", *small]) == 0
    ws = json.loads((run / "record.json").read_text())["warm_start"]
    assert ws["steps"] == 3 * 4 and 0.0 <= ws["actor_accuracy"] <= 1.0 and "critic_rmse" in ws
    # a resumed run keeps its warm start and does not fit again
    assert train.main(["selector", "--run-dir", str(run), "--iterations", "2", *small]) == 0
    assert json.loads((run / "record.json").read_text())["warm_start"] == ws
