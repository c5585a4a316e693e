"""training.run_env: a tiny run's checkpoint back in its environment, the run folder untouched."""

import pytest
import yaml

from multigait_control.training import train
from multigait_control.training.run_env import load_run, stepped


def test_a_run_loads_at_its_iteration_and_steps_without_touching_the_run(tmp_path):
    cfg = {"gait": "walk", "seed": 2, "iterations": 1, "model": {"encoder_bf16": False},
           "env": {"num_envs": 8, "num_models": 1, "nthread": 1, "terrain_levels": 2, "tile_size": 4.0},
           "runner": {"num_steps_per_env": 4, "save_interval": 1}}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    assert train.main(["walk", "--config", str(path), "--run-dir", str(run)]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in run.iterdir()}
    with load_run("walk", run, ["env.reward.alpha.velocity=0.0"]) as (runner, record):
        assert record["iterations"] == 1 and runner.env.num_envs == 8
        assert runner.env_cfg.reward.alpha["velocity"] == 0.0
        seen = [e["power"].shape for _, e in stepped(runner, 5, 2, stochastic=False)]
    assert seen == [(8,)] * 3
    assert {p.name: p.stat().st_mtime_ns for p in run.iterdir()} == before
    with pytest.raises(SystemExit):
        with load_run("walk", tmp_path / "none"):
            pass
