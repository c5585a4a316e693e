"""experiments.overcommand: the pairs it deals out, its summary on hand-made records, the
observation index it writes, and its refusals."""

import numpy as np
import pytest
import torch

from experiments import overcommand as O
from multigait_control.training.rewards import TERMS


def test_pairs_are_dealt_out_evenly_and_too_few_envs_are_refused():
    cmd, k = O.assign([0.1, 0.3], [1.0, 1.5], 10)
    pairs = list(zip(cmd.tolist(), k.tolist(), strict=True))
    assert {p: pairs.count(p) for p in set(pairs)} == {(0.1, 1.0): 3, (0.1, 1.5): 3, (0.3, 1.0): 2, (0.3, 1.5): 2}
    with pytest.raises(ValueError, match="at least as many environments"):
        O.assign([0.1, 0.3], [1.0, 1.5], 3)


def test_summary_averages_over_steps_not_falling_and_counts_falls_per_second():
    cmd = np.array([0.2, 0.2, 0.2, 0.2])
    k = np.array([1.0, 1.0, 1.5, 1.5])
    steps = 5
    rec = {t: np.full((steps, 4), 0.5) for t in TERMS}
    rec["velocity"][:, 2:] = 1.0
    rec["vx"] = np.tile([0.1, 0.1, 0.2, 0.2], (steps, 1))
    fell = np.zeros((steps, 4), bool)
    fell[0, 1] = True
    rec["vx"][0, 1] = -5.0  # a falling step's reading is left out
    rows = {r["factor"]: r for r in O.summarise(cmd, k, rec, fell, seconds=0.1)}
    assert rows[1.0]["speed"] == pytest.approx(0.1) and rows[1.0]["speed_ratio"] == pytest.approx(0.5)
    assert rows[1.5]["speed_ratio"] == pytest.approx(1.0) and rows[1.5]["shown"] == pytest.approx(0.3)
    assert rows[1.5]["reward"] - rows[1.0]["reward"] == pytest.approx(0.5)
    assert rows[1.0]["falls_per_s"] == pytest.approx(1 / (2 * 0.1)) and rows[1.5]["falls_per_s"] == 0.0


def test_the_command_index_is_where_the_environment_writes_the_forward_command():
    from multigait_control.training.env import EnvConfig, GaitEnv

    env = GaitEnv(EnvConfig(gait="walk", num_envs=3, nthread=1, curriculum=False, randomize=False,
                            projectile_rate=0.0))
    env.command[:] = [[0.37, 0.0, 0.0], [0.11, 0.0, 0.2], [0.0, 0.0, 0.0]]
    obs, _, _, _ = env.step(torch.zeros(3, 12))
    np.testing.assert_allclose(obs["policy"][:, O.COMMAND_VX].numpy(),
                               env.command[:, 0] * env.cfg.obs.lin_vel_scale, rtol=1e-6)


@pytest.mark.parametrize("args", [["--steps", "10", "--warmup", "50"], ["--factors", "1.0", "-1.0"],
                                  ["--commands", "0.0"]])
def test_bad_arguments_are_refused_before_the_run_loads(args, capsys):
    with pytest.raises(SystemExit) as e:
        O.main(["walk", "--run-dir", "/nonexistent", "--frequency", "0.8", *args])
    assert e.value.code == 2


def test_end_to_end_on_a_tiny_run_scores_under_the_probes_settings(tmp_path):
    import json

    import yaml

    from multigait_control.training import train

    cfg = {"gait": "walk", "seed": 2, "iterations": 1, "model": {"encoder_bf16": False},
           "env": {"num_envs": 8, "num_models": 1, "nthread": 1, "terrain_levels": 2, "tile_size": 4.0},
           "runner": {"num_steps_per_env": 4, "save_interval": 1}}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    assert train.main(["walk", "--config", str(path), "--run-dir", str(run)]) == 0
    out = tmp_path / "probe.json"
    assert O.main(["walk", "--run-dir", str(run), "--frequency", "0.8", "--commands", "0.2", "--factors", "1.0", "1.5",
                   "--steps", "6", "--warmup", "2", "--flat", "--set", "env.reward.alpha.velocity=0.0",
                   "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["flat"] and rep["set"] == ["env.reward.alpha.velocity=0.0"]
    for mode in ("deterministic", "stochastic"):
        rows = rep[mode]
        assert [(r["command"], r["factor"], r["envs"]) for r in rows] == [(0.2, 1.0, 4), (0.2, 1.5, 4)]
        assert all(r["terms"]["velocity"] == 0.0 and r["terms"]["orientation"] > 0.0 for r in rows)
        assert all(r["reward"] == pytest.approx(sum(r["terms"].values())) for r in rows)
