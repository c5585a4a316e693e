"""training.train and training.config: stages, resume, records, --set and what the config reaches."""

import dataclasses

import numpy as np
import pytest
import torch
from train_testutil import small_env

from multigait_control.core.policy_file import load_policy
from multigait_control.training.config import build, load_config
from multigait_control.training.env import GaitEnv
from multigait_control.training.export import export_policy


def test_train_command_stages_resume_and_record(tmp_path):
    """The training command end to end on a tiny env: a stage boundary changes the config in
    the same run, a second call resumes, and the record keeps the config history."""
    import csv
    import json

    import pytest
    import yaml

    from multigait_control.training import train

    cfg = {"gait": "trot", "seed": 3, "iterations": 3,
           "env": {"num_envs": 8, "num_models": 1, "nthread": 1, "terrain_levels": 2, "tile_size": 4.0},
           "runner": {"num_steps_per_env": 4, "save_interval": 1},
           "stages": [{"from": 2, "set": {"ppo.entropy_coef": 0.002, "env.reward.alpha.velocity": 3.0}}]}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert train.load_config("trot", str(path), [], iteration=1)["ppo"]["entropy_coef"] == 0.005
    at2 = train.load_config("trot", str(path), ["ppo.entropy_coef=0.003"], iteration=2)
    assert at2["ppo"]["entropy_coef"] == 0.003 and at2["env"]["reward"]["alpha"]["velocity"] == 3.0
    assert train.next_stage(at2["stages"], 1) == 2 and train.next_stage(at2["stages"], 2) is None

    run = tmp_path / "run"
    assert train.main(["trot", "--config", str(path), "--run-dir", str(run)]) == 0
    rec = json.loads((run / "record.json").read_text())
    assert rec["iterations"] == 3 and rec["steps"] == 3 * 4 * 8 and rec["seed"] == 3
    assert [h["iteration"] for h in rec["config_history"]] == [0, 2]
    assert rec["config_history"][1]["config"]["ppo"]["entropy_coef"] == 0.002
    assert rec["config"]["env"]["reward"]["alpha"]["velocity"] == 3.0
    assert len(list(csv.DictReader(open(run / "curve.csv")))) == 3

    state = torch.load(run / "latest.pt", weights_only=False)
    assert len(state["curriculum"]["level"]) == 8 and "vx_max" in state["curriculum"]
    state["curriculum"]["level"] = [1] * 8  # as if the robots had climbed a level
    torch.save(state, run / "latest.pt")
    assert train.main(["trot", "--config", str(path), "--run-dir", str(run), "--iterations", "4"]) == 0
    # no episode ended in the one iteration since, so the restored levels are saved unchanged
    assert torch.load(run / "latest.pt", weights_only=False)["curriculum"]["level"] == [1] * 8
    rec = json.loads((run / "record.json").read_text())
    assert rec["iterations"] == 4 and len(rec["config_history"]) == 2  # resumed, same config
    assert [int(r["iteration"]) for r in csv.DictReader(open(run / "curve.csv"))] == [1, 2, 3, 4]
    # resumed under the stride-filtered velocity error: the critic gains the filter's state
    assert train.main(["trot", "--config", str(path), "--run-dir", str(run), "--iterations", "5",
                       "--set", "env.reward.velocity_filter_periods=1.0"]) == 0
    rec = json.loads((run / "record.json").read_text())
    assert rec["critic_widened"] == [{"iteration": 4, "inputs": 3}] and len(rec["config_history"]) == 3
    widened = torch.load(run / "latest.pt", weights_only=False)["critic_state_dict"]["mlp.0.weight"]
    assert widened.shape[1] == state["critic_state_dict"]["mlp.0.weight"].shape[1] + 3
    # and with the gait frequency as an input: the actor and the critic gain one each
    assert train.main(["trot", "--config", str(path), "--run-dir", str(run), "--iterations", "6", "--set",
                       "env.reward.velocity_filter_periods=1.0", "--set", "env.obs.frequency_input=true"]) == 0
    rec = json.loads((run / "record.json").read_text())
    assert rec["actor_widened"] == [{"iteration": 5, "inputs": 1}]
    assert rec["critic_widened"] == [{"iteration": 4, "inputs": 3}, {"iteration": 5, "inputs": 1}]

    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**cfg, "stages": [{"from": 2, "ppo.entropy_coef": 0.1}]}))
    with pytest.raises(ValueError, match="each stage"):
        train.load_config("trot", str(bad), [])


def test_git_commit_marks_uncommitted_source(tmp_path):
    import subprocess

    from multigait_control.training.config import git_commit

    assert git_commit(tmp_path) == "unknown"
    run = lambda *a: subprocess.run(["git", "-C", str(tmp_path), *a], check=True, capture_output=True)  # noqa: E731
    run("init", "-q")
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "train.yaml").write_text("a: 1\n")
    run("add", ".")
    run("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    sha = subprocess.check_output(["git", "-C", str(tmp_path), "rev-parse", "HEAD"], text=True).strip()
    assert git_commit(tmp_path) == sha
    (tmp_path / "runs.log").write_text("outside src: not code\n")
    assert git_commit(tmp_path) == sha
    (tmp_path / "src" / "train.yaml").write_text("a: 2\n")
    assert git_commit(tmp_path) == sha + "+dirty"


def test_set_reads_exponent_floats():
    cfg = load_config("trot", None, ["ppo.estimator_lr=1e-4", "runner.save_interval=5", "model.encoder_bf16=false"])
    assert cfg["ppo"]["estimator_lr"] == pytest.approx(1e-4) and isinstance(cfg["ppo"]["estimator_lr"], float)
    assert cfg["runner"]["save_interval"] == 5 and cfg["model"]["encoder_bf16"] is False


def test_target_margin_reaches_the_environment_and_the_policy_file(tmp_path):
    """``--set env.pd.target_margin=2.5``: the training env's targets may pass the joint limits
    and the exported policy says so, so every evaluation runs it as trained."""
    from multigait_control.core.policy_file import trained_target_margin
    from multigait_control.training.config import make_env_config
    from multigait_msgs_py import robot

    cfg = load_config("trot", None, ["env.pd.target_margin=2.5", "env.num_envs=2", "env.nthread=1"])
    env_cfg = make_env_config(cfg)
    assert env_cfg.pd.target_margin == 2.5 and env_cfg.pd.kp == 20.0
    env = GaitEnv(dataclasses.replace(env_cfg, curriculum=False))
    _, target = env._actions_to_targets(torch.full((2, 12), 8.0))
    assert np.all(target[:, 2::3] > robot.JOINT_UPPER[2])  # the knees, past their stop
    clipped = GaitEnv(dataclasses.replace(env_cfg, curriculum=False, pd=dataclasses.replace(env_cfg.pd,
                                                                                          target_margin=0.0)))
    assert np.all(clipped._actions_to_targets(torch.full((2, 12), 8.0))[1] <= robot.JOINT_UPPER)
    alg = build(cfg, env)
    path = export_policy(alg, env_cfg, {"gait": "trot", "config": cfg, "steps": 1, "iterations": 1,
                                        "wall_time_s": 1.0, "seed": 1, "commits": ["x"]}, tmp_path / "trot.pt")
    assert trained_target_margin(load_policy(path).metadata) == 2.5


def test_observation_noise_is_settable_from_the_config():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training.config import make_env_config

    cfg = make_env_config(load_config("walk", None, ["env.obs.noise_joint_vel=0.0"]))
    assert cfg.obs.noise_joint_vel == 0.0
    assert cfg.obs.noise_ang_vel == ObservationConfig().noise_ang_vel  # the rest stay as they were
    with pytest.raises(TypeError):
        make_env_config(load_config("walk", None, ["env.obs.noise_typo=0.0"]))


def test_a_resumed_run_uses_the_configs_estimator_lr_not_the_checkpoints():
    env = small_env()
    base = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    saved = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-3"]), env).save()
    resumed = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-4"]), env)
    resumed.load(saved, None, strict=True)
    assert [g["lr"] for g in resumed.estimator_optimizer.param_groups] == [pytest.approx(1e-4)]


def test_a_resumed_curve_keeps_its_rows_and_gains_newly_logged_columns(tmp_path):
    import csv

    from multigait_control.training.runner import TrainLog

    (tmp_path / "curve.csv").write_text("iteration,mean_reward\n1,5.0\n")
    log = TrainLog(tmp_path, "trot", 1, 3)
    log.write({"iteration": 2, "mean_reward": 6.0, "loss_policy_kl_estimator": 0.002})
    log.close()
    rows = list(csv.DictReader(open(tmp_path / "curve.csv")))
    assert [r["iteration"] for r in rows] == ["1", "2"]
    assert rows[0]["mean_reward"] == "5.0" and rows[0]["loss_policy_kl_estimator"] == ""
    assert float(rows[1]["loss_policy_kl_estimator"]) == 0.002
