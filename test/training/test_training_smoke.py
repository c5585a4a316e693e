"""rsl-rl-lib smoke tests: fail loudly if the pinned library's API moves."""

import dataclasses

import numpy as np
import pytest
import rsl_rl
import rsl_rl.algorithms
import torch

from multigait_control.core.policy_file import load_policy
from multigait_control.training.config import build, load_config
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_control.training.export import export_policy
from multigait_control.training.rewards import TERMS
from multigait_control.training.runner import rollout
from multigait_msgs_py.gait_table import THETA_PERIOD


def small_env(**kw):
    cfg = EnvConfig(gait="trot", num_envs=16, num_models=2, nthread=1, terrain_levels=2, tile_size=4.0, **kw)
    return GaitEnv(cfg)


def test_pinned_version():
    from importlib.metadata import version

    assert version("rsl-rl-lib") == "5.5.1", "the training code is written against rsl-rl-lib 5.5.1"
    assert hasattr(rsl_rl.algorithms, "PPO")


def test_env_step_shapes_and_reward_terms():
    env = small_env()
    obs = env.get_observations()
    assert obs["policy"].shape == (16, 53) and obs["history"].shape == (16, 750)
    logs = {}
    for _ in range(30):
        obs, rew, done, extras = env.step(torch.zeros(16, 12))
        logs.update(extras["log"])
        assert torch.isfinite(rew).all()
        assert (rew > 0).all()  # every kernel term is positive
    assert "time_outs" in extras
    assert "/metrics/vel_error" in logs
    assert {"/metrics/speed_ratio_low", "/metrics/speed_ratio_high"} <= logs.keys()
    # the raw errors behind every kernel, for experiments/reward_kernels.py
    errors = extras["eval"]["errors"]
    assert set(errors) == set(TERMS) and all(np.shape(errors[k]) == (16,) for k in TERMS)
    assert np.all(errors["swing"] >= 0.0) and np.all(np.isfinite(errors["energy"]))


def _one_update(alg, env, steps=4):
    """One rollout of ``steps`` control steps and one PPO update; returns the losses."""
    rollout(env, alg, env.get_observations(), steps, torch.get_num_threads())
    return alg.update()


def test_one_ppo_iteration_and_export(tmp_path):
    env = small_env()
    # float32 throughout, so the export must equal the eager network to float precision
    # (the bfloat16 encoder has its own test below)
    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"])
    alg = build(cfg, env)
    losses = _one_update(alg, env)
    for key in ("value", "surrogate", "estimator_velocity", "estimator_reconstruction"):
        assert np.isfinite(losses[key]), key
    record = {"seed": 1, "iterations": 1, "steps": 64, "wall_time_s": 1.0, "config": cfg}
    out = export_policy(alg, env.cfg, record, tmp_path / "trot.pt")
    p = load_policy(out, gait="trot")
    x = torch.randn(3, 803)
    with torch.no_grad():
        a1 = p.module(x)
    from tensordict import TensorDict

    actor = alg.get_policy()
    actor.eval()
    with torch.no_grad():
        a2 = actor(TensorDict({"policy": x[:, :53], "history": x[:, 53:]}, batch_size=[3]))
    torch.testing.assert_close(a1, a2, rtol=1e-5, atol=1e-6)
    assert p.metadata["training"]["steps"] == 64


def test_rewards_are_all_logged():
    env = small_env(episode_length_s=0.1)
    seen = set()
    for _ in range(10):
        _, _, _, ex = env.step(torch.zeros(16, 12))
        seen |= {k.split("/")[-1] for k in ex["log"] if k.startswith("/reward/")}
    assert seen == set(TERMS)


def test_randomisation_changes_models():
    env = small_env()
    params = env.model_params
    assert params.shape == (2, 4)
    assert np.all((params[:, 0] >= -2) & (params[:, 0] <= 4))
    assert np.all((params[:, 1] >= 0.3) & (params[:, 1] <= 1.7))
    fixed = dataclasses.replace(env.cfg, randomize=False)
    env2 = GaitEnv(fixed)
    np.testing.assert_array_equal(env2.model_params, [[0, 1, 1, 1]] * 2)


def test_each_env_has_its_own_randomised_model_by_default():
    env = GaitEnv(EnvConfig(gait="trot", num_envs=6, nthread=1, terrain_levels=2, tile_size=4.0))
    assert len(env.models) == 6 and list(env.model_of_env) == list(range(6))
    before = env.model_params.copy()
    env.reset_idx(np.array([2]))
    changed = np.any(env.model_params != before, axis=1)
    assert changed[2] and not changed[[0, 1, 3, 4, 5]].any()  # nobody else's dynamics moved
    m = env.models[2]
    assert m.geom_friction[0, 0] == env.model_params[2, 1]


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


def test_encoder_bf16_keeps_float32_outputs_close_to_float32_and_exports_float32(tmp_path):
    """model.encoder_bf16 runs only the history encoder's products in bfloat16: its outputs
    come back as float32 within bfloat16 rounding of the float32 encoder, the PPO update
    runs, and the exported policy is the float32 network (no autocast in TorchScript)."""
    env = small_env()
    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=true"])
    alg = build(cfg, env)
    actor = alg.get_policy()
    assert actor.encoder_bf16
    x = torch.randn(64, actor.policy_dim + actor.history_dim)
    with torch.no_grad():
        z16, lv16, v16 = actor.encode(x)
        actor.encoder_bf16 = False
        z32, lv32, v32 = actor.encode(x)
        actor.encoder_bf16 = True
    assert z16.dtype == torch.float32 and v16.dtype == torch.float32
    scale = float(torch.cat([z32, lv32, v32], 1).abs().max())
    err = float(torch.cat([z16 - z32, lv16 - lv32, v16 - v32], 1).abs().max())
    assert 0.0 < err < 0.05 * scale  # bfloat16 really ran, and within its rounding
    losses = _one_update(alg, env)
    assert np.isfinite(losses["surrogate"]) and np.isfinite(losses["estimator_velocity"])
    record = {"seed": 1, "iterations": 1, "steps": 64, "wall_time_s": 1.0, "config": cfg}
    p = load_policy(export_policy(alg, env.cfg, record, tmp_path / "trot.pt"), gait="trot")
    xin = torch.randn(3, 803)
    actor.encoder_bf16 = False
    actor.eval()
    from tensordict import TensorDict

    with torch.no_grad():
        ref = actor(TensorDict({"policy": xin[:, :53], "history": xin[:, 53:]}, batch_size=[3]))
        torch.testing.assert_close(p.module(xin), ref, rtol=1e-5, atol=1e-6)


def test_encoder_bf16_on_a_cpu_without_native_bfloat16_warns_and_keeps_the_recipe(monkeypatch):
    """Emulated bfloat16 made training 5.4x slower on an AVX2 CPU: build says so, and still
    builds what the recipe asks for (its numerics are part of the record)."""
    import warnings

    from multigait_control.training import model

    env = small_env()
    monkeypatch.setattr(model, "native_bf16", lambda: False)
    with pytest.warns(UserWarning, match="encoder_bf16=false"):
        alg = build(load_config("trot", None, ["model.encoder_bf16=true"]), env)
    assert alg.get_policy().encoder_bf16
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not build(load_config("trot", None, ["model.encoder_bf16=false"]), env).get_policy().encoder_bf16
        monkeypatch.setattr(model, "native_bf16", lambda: True)
        assert build(load_config("trot", None, ["model.encoder_bf16=true"]), env).get_policy().encoder_bf16


def test_command_resampling_changes_commands_within_episodes_only_when_asked():
    steps = 5  # 0.1 s at 50 Hz
    for resample, expect_change in ((0.0, False), (0.1, True)):
        env = small_env(command_resample_s=resample, zero_command_prob=0.0)
        before = env.command.copy()
        for t in range(steps):
            env.step(torch.zeros(16, 12))
            running = env.episode_length_buf.numpy() == t + 1  # no reset since the start
            if t < steps - 1:
                assert np.array_equal(env.command[running], before[running]), "changed before its time"
        kept = env.episode_length_buf.numpy() == steps
        assert kept.sum() >= 8
        changed = np.any(env.command[kept] != before[kept], axis=1)
        assert changed.all() if expect_change else not changed.any()
        assert np.all(env.command[:, 0] <= env.vx_max + 1e-12) and np.all(env.command[:, 0] >= env.cfg.vx_range[0])
        assert np.all(np.abs(env.command[:, 2]) <= max(abs(v) for v in env.cfg.yaw_range) + 1e-12)
        obs = env.get_observations()["policy"]
        assert obs.shape == (16, 53)


def test_frequency_resampling_changes_the_gait_period_without_a_phase_jump():
    steps = 5
    env = small_env(command_resample_s=0.1, frequency_resample=True, zero_command_prob=0.0)
    before = env.phase.period.copy()
    clock = env.phase.clock.copy()
    for _ in range(steps):
        env.step(torch.zeros(16, 12))
    kept = env.episode_length_buf.numpy() == steps
    assert kept.sum() >= 8
    period = env.phase.period[kept]
    assert np.all(period[:, 0] != before[kept, 0]) and np.all(period == period[:, :1])  # one period per env
    lo, hi = env.cfg.freq_range
    assert np.all((1.0 / period >= lo - 1e-9) & (1.0 / period <= hi + 1e-9))
    np.testing.assert_array_equal(env.theta[kept, 8:12], period)
    # the change came after the 5th step's clock advance, and kept the clock (no phase jump)
    dt = env.cfg.control_dt
    expect = np.mod(clock[kept] + steps * dt / before[kept], 1.0)
    np.testing.assert_allclose(env.phase.clock[kept], expect, atol=1e-9)
    env = small_env(command_resample_s=0.1, zero_command_prob=0.0)  # commands only, by default
    before = env.phase.period.copy()
    for _ in range(steps):
        env.step(torch.zeros(16, 12))
    kept = env.episode_length_buf.numpy() == steps
    np.testing.assert_array_equal(env.phase.period[kept], before[kept])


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


@pytest.mark.parametrize("terminate", [False, True])
def test_a_robot_folding_onto_its_knees_is_seen_and_can_end_the_episode(terminate):
    """Folding the legs lays the thighs on the ground: the step reports it, and with
    terminate_on_body_contact the episode ends there as a fall; a standing robot neither."""
    from multigait_msgs_py import robot

    env = GaitEnv(EnvConfig(num_envs=2, nthread=1, curriculum=False, randomize=False, projectile_rate=0.0,
                            init_noise=0.0, terminate_on_body_contact=terminate))
    env.reset_idx(np.arange(2), first=True)
    fold = (np.array([0.9, 0.9, 0.9, 0.9]) - robot.DEFAULT_JOINT_POS[1::3]) / 0.25
    act = torch.zeros(2, 12)
    act[0, 1::3] = torch.as_tensor(fold, dtype=torch.float32)
    act[0, 2::3] = (-2.6 + 1.5) / 0.25
    seen = np.zeros(2, bool)
    fell = np.zeros(2, bool)
    for _ in range(40):
        _, _, _, extras = env.step(act)
        seen |= extras["eval"]["body_contact"]
        fell |= extras["eval"]["fell"]
        if seen[0]:
            break
    assert seen[0] and not seen[1]
    assert fell[0] == terminate and not fell[1]
    assert "/metrics/body_contact" in extras["log"]


def test_update_logs_how_far_ppo_and_the_estimator_moved_the_policy():
    base = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    env = small_env()
    frozen = build(load_config("trot", None, [*base, "ppo.estimator_lr=0"]), env)
    losses = _one_update(frozen, env)
    assert losses["policy_kl_ppo"] > 0.0
    assert losses["policy_kl_estimator"] == 0.0  # lr 0: the estimator pass leaves the policy as it was
    env = small_env()
    moving = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-2"]), env)
    assert _one_update(moving, env)["policy_kl_estimator"] > 0.0


def test_a_resumed_run_uses_the_configs_estimator_lr_not_the_checkpoints():
    env = small_env()
    base = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    saved = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-3"]), env).save()
    resumed = build(load_config("trot", None, [*base, "ppo.estimator_lr=1e-4"]), env)
    resumed.load(saved, None, strict=True)
    assert [g["lr"] for g in resumed.estimator_optimizer.param_groups] == [pytest.approx(1e-4)]


def test_command_curriculum_pools_finished_episodes_across_steps():
    env = small_env(command_curriculum=True, command_curriculum_start=0.5, command_curriculum_episodes=4,
                    command_curriculum_error=0.3)
    top = env.vx_max
    for _ in range(3):  # one episode ends per step, as after falls and resets have spread them
        env._command_curriculum(np.array([0.1]))
    assert env.vx_max == top
    env._command_curriculum(np.array([0.1]))
    assert env.vx_max == pytest.approx(top + 0.1)
    env._command_curriculum(np.array([0.5, 0.5, 0.1, 0.1]))  # pooled mean 0.3: not under the threshold
    assert env.vx_max == pytest.approx(top + 0.1)


def test_command_curriculum_first_recipes_rule_needs_eight_endings_in_one_step():
    env = small_env(command_curriculum=True, command_curriculum_start=0.5, command_curriculum_episodes=0)
    top = env.vx_max
    for _ in range(20):
        env._command_curriculum(np.array([0.1]))
    assert env.vx_max == top
    env._command_curriculum(np.full(8, 0.1))
    assert env.vx_max == pytest.approx(top + 0.1)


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


def test_velocity_filter_scores_the_low_passed_velocity_and_restarts_at_reset():
    from multigait_control.training import rewards as R

    env = small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    plain = small_env()
    for _ in range(10):
        _, _, _, extras = env.step(torch.zeros(16, 12))
        _, _, _, ref = plain.step(torch.zeros(16, 12))
    v = env.vel_filtered
    expect = R.velocity_error(env.command, v, v[:, 2], env.cfg.reward.yaw_weight)
    np.testing.assert_allclose(extras["eval"]["errors"]["velocity"], expect)
    # the same robots unfiltered score their instantaneous velocity, which differs
    assert not np.allclose(ref["eval"]["errors"]["velocity"], expect)
    env.reset_idx(np.array([0, 3]))
    assert np.all(env.vel_filtered[[0, 3]] == 0.0) and np.any(env.vel_filtered[1] != 0.0)


def test_observation_noise_is_settable_from_the_config():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training.config import make_env_config

    cfg = make_env_config(load_config("walk", None, ["env.obs.noise_joint_vel=0.0"]))
    assert cfg.obs.noise_joint_vel == 0.0
    assert cfg.obs.noise_ang_vel == ObservationConfig().noise_ang_vel  # the rest stay as they were
    with pytest.raises(TypeError):
        make_env_config(load_config("walk", None, ["env.obs.noise_typo=0.0"]))


def test_with_the_velocity_filter_the_critic_sees_the_filters_state():
    from multigait_control.training import rewards as R
    from multigait_control.training.critic_layout import PRIVILEGED_DIM, REWARD_STATE_DIM

    plain, env = small_env(), small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    for _ in range(5):
        obs, *_ = env.step(torch.zeros(16, 12))
    assert plain.get_observations()["critic"].shape[-1] == 53 + PRIVILEGED_DIM  # as the committed policies
    assert obs["critic"].shape[-1] == 53 + PRIVILEGED_DIM + REWARD_STATE_DIM
    np.testing.assert_allclose(obs["critic"][:, -REWARD_STATE_DIM:].numpy(), env.vel_filtered, rtol=1e-6, atol=1e-7)
    assert np.any(env.vel_filtered != 0.0)


def test_a_critic_trained_without_the_reward_state_is_widened_and_values_as_before():
    from multigait_control.training import rewards as R
    from multigait_control.training.model import widen_critic_inputs

    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"])
    old_env = small_env()
    old = build(cfg, old_env)
    _one_update(old, old_env)  # Adam moments and a moved normaliser, as in a real checkpoint
    state = old.save()
    env = small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    new = build(load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]), env)
    n_in = new.critic.state_dict()["mlp.0.weight"].shape[1]
    assert widen_critic_inputs(state, n_in) == 3 and widen_critic_inputs(state, n_in) == 0
    new.load(state, None, strict=True)
    obs = env.get_observations()
    narrow = obs.clone()
    narrow["critic"] = obs["critic"][:, :-3]
    old.critic.eval(), new.critic.eval()
    with torch.no_grad():
        torch.testing.assert_close(new.critic(obs), old.critic(narrow))
    _one_update(new, env)  # the widened optimiser state steps
    with pytest.raises(ValueError, match="more than"):
        widen_critic_inputs(new.save(), n_in - 1)


def test_with_the_frequency_input_the_actor_and_the_critic_see_the_gait_frequency():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training import rewards as R

    env = small_env(obs=ObservationConfig(frequency_input=True), reward=R.RewardConfig(velocity_filter_periods=1.0))
    for _ in range(3):
        obs, *_ = env.step(torch.zeros(16, 12))
    freq = 1.0 / env.theta[:, THETA_PERIOD]
    assert obs["policy"].shape[-1] == 54 and obs["history"].shape[-1] == 750
    np.testing.assert_allclose(obs["policy"][:, 53].numpy(), freq, rtol=1e-6)
    np.testing.assert_allclose(obs["critic"][:, -1].numpy(), freq, rtol=1e-6)  # after the filter's state
    np.testing.assert_allclose(obs["critic"][:, -4:-1].numpy(), env.vel_filtered, rtol=1e-6, atol=1e-7)
    assert len(np.unique(np.round(freq, 6))) > 1  # drawn per environment over freq_range


def test_an_actor_trained_without_the_frequency_is_widened_and_acts_as_before():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training.model import widen_actor_inputs, widen_critic_inputs

    cfg = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    old_env = small_env()
    old = build(load_config("trot", None, cfg), old_env)
    _one_update(old, old_env)
    state = old.save()
    obs_cfg = ObservationConfig(frequency_input=True)
    env = small_env(obs=obs_cfg)
    new = build(load_config("trot", None, cfg), env)
    assert widen_actor_inputs(state, obs_cfg.policy_dim, obs_cfg.obs_dim, [1.8], [0.12]) == 1
    assert widen_critic_inputs(state, new.critic.state_dict()["mlp.0.weight"].shape[1]) == 1
    new.load(state, None, strict=True)
    norm = new.actor.state_dict()["obs_normalizer._mean"]
    assert norm.shape[1] == 54 + 750 and float(norm[0, 53]) == pytest.approx(1.8)
    obs = env.get_observations()
    narrow = obs.clone()
    narrow["policy"] = obs["policy"][:, :53]
    old.actor.eval(), new.actor.eval()
    with torch.no_grad():
        torch.testing.assert_close(new.actor(obs), old.actor(narrow))
    _one_update(new, env)
    with pytest.raises(ValueError, match="more than"):
        widen_actor_inputs(new.save(), 53, 803)
