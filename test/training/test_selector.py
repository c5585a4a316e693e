"""The learned gait selector's pieces: its distribution, TorchScript export and env observation."""

import json

import numpy as np
import pytest
import torch

from multigait_control.core.selection import LearnedSelector, learned_selector_available
from multigait_control.core.selector_observation import FREQUENCY_RANGES, SelectorObsConfig
from multigait_control.training.selector_model import GaitChoiceDistribution, SelectorModule, make_actor
from multigait_control.training.selector_runner import export_selector
from multigait_msgs_py.gait_table import GAIT_NAMES


def test_distribution_log_prob_kl_and_entropy_are_consistent():
    torch.manual_seed(0)
    d = GaitChoiceDistribution(2, init_std=0.5)
    out = torch.randn(4000, 6)
    d.update(out)
    a = d.sample()
    assert a.shape == (4000, 2) and set(a[:, 0].unique().tolist()) <= {0.0, 1.0, 2.0}
    # the gait frequencies follow the logits' softmax
    share = torch.bincount(a[:, 0].long(), minlength=3).float() / 4000
    p = torch.softmax(out[:, :3], -1).mean(0)
    assert torch.allclose(share, p, atol=0.03)
    params = d.params
    assert torch.allclose(d.kl_divergence(params, params), torch.zeros(4000), atol=1e-6)
    # -E[log p] estimates the entropy
    assert abs(-d.log_prob(a).mean().item() - d.entropy.mean().item()) < 0.05
    d2 = GaitChoiceDistribution(2, init_std=0.5)
    d2.update(out + 0.3)
    assert (d2.kl_divergence(params, d2.params) > 0).all()


def _export(tmp_path, hashes=None):
    torch.manual_seed(1)
    cfg = SelectorObsConfig()
    actor = make_actor(cfg.obs_dim)
    actor.update_normalization({"policy": torch.randn(64, cfg.obs_dim) * 2 + 1})
    hashes = hashes or {g: "0" * 64 for g in GAIT_NAMES}
    out = export_selector(actor, cfg, hashes, {"iterations": 0}, tmp_path / "selector.pt")
    return actor, out


def test_torchscript_selector_matches_eager(tmp_path):
    actor, path = _export(tmp_path)
    eager = SelectorModule(actor).eval()
    loaded = LearnedSelector(path)
    x = torch.randn(16, loaded.obs_dim) * 2
    with torch.no_grad():
        want = eager(x)
        script = loaded.module(x)
        raw = actor.mlp(actor.obs_normalizer(x))
    assert torch.allclose(script, want, atol=1e-6)
    # the frequencies are the mean u mapped into each gait's range
    lo = torch.tensor([FREQUENCY_RANGES[g][0] for g in GAIT_NAMES])
    hi = torch.tensor([FREQUENCY_RANGES[g][1] for g in GAIT_NAMES])
    assert torch.allclose(want[:, 3:], lo + (raw[:, 3:].clamp(-1, 1) + 1) / 2 * (hi - lo), atol=1e-6)
    cmd = loaded.select(x[0].numpy())
    g = int(torch.argmax(want[0, :3]))
    assert cmd.active_gait == GAIT_NAMES[g] and cmd.frequency == pytest.approx(float(want[0, 3 + g]), rel=1e-5)


def test_metadata_carries_layout_order_ranges_and_hashes(tmp_path):
    _, path = _export(tmp_path, {"walk": "a" * 64, "trot": "b" * 64, "gallop": "c" * 64})
    meta = LearnedSelector(path).metadata
    assert meta["gait_order"] == list(GAIT_NAMES)
    assert [k for k, _ in meta["observation"]["layout"]] == ["height_map", "command", "proprio_history",
                                                             "previous_action"]
    assert meta["frequency_ranges"] == {g: list(r) for g, r in FREQUENCY_RANGES.items()}
    assert meta["gait_policies"]["trot"] == "b" * 64
    json.dumps(meta)


def test_learned_selector_needs_the_gait_policies_it_was_trained_over(tmp_path):
    import hashlib
    import shutil

    from multigait_control.core.paths import policy_dir

    for g in GAIT_NAMES:
        shutil.copy(policy_dir() / f"{g}.pt", tmp_path / f"{g}.pt")
    hashes = {g: hashlib.sha256((tmp_path / f"{g}.pt").read_bytes()).hexdigest() for g in GAIT_NAMES}
    _export(tmp_path, hashes)
    sel, why = learned_selector_available(tmp_path)
    assert sel is not None and why == ""
    (tmp_path / "walk.pt").write_bytes((tmp_path / "walk.pt").read_bytes() + b"x")
    sel, why = learned_selector_available(tmp_path)
    assert sel is None and "walk.pt" in why
    assert "does not exist" in learned_selector_available(tmp_path / "none")[1]


def test_selector_env_observation_has_the_documented_layout():
    from multigait_control.core.observation import scale_command
    from multigait_control.training.selector_env import SelectorEnv, SelectorEnvConfig
    from multigait_sim import terrain as T

    env = SelectorEnv(SelectorEnvConfig(num_envs=3, nthread=1, curriculum=False, randomize=False))
    cfg = env.cfg.obs
    sizes = dict(cfg.layout())
    _, _, _, extras = env.step(torch.tensor([[0.0, -1.0], [1.0, 0.0], [2.0, 1.0]]))
    obs = env.get_observations()["policy"].numpy()
    assert obs.shape == (3, cfg.obs_dim) == (3, 91 + 3 + 750 + 4)
    at = np.cumsum([0] + [n for _, n in cfg.layout()])
    seg = {k: obs[:, at[i]:at[i + 1]] for i, (k, _) in enumerate(cfg.layout())}
    e = env.env
    qpos = e.state[:, 1:1 + e.nq]
    hm = T.height_map(e.terrain, qpos[:, 0:3], 2 * np.arctan2(qpos[:, 6], qpos[:, 3]))
    np.testing.assert_allclose(seg["height_map"], hm.reshape(3, -1), atol=1e-5)
    assert sizes["height_map"] == T.HEIGHT_MAP_XS.size * T.HEIGHT_MAP_YS.size
    np.testing.assert_allclose(seg["command"], scale_command(e.command, cfg.obs), atol=1e-5)
    np.testing.assert_allclose(seg["proprio_history"], e.obs_builder.history.reshape(3, -1), atol=1e-5)
    np.testing.assert_allclose(seg["previous_action"][:, :3], np.eye(3))  # walk, trot, gallop as chosen
    want_f = [FREQUENCY_RANGES["walk"][0], np.mean(FREQUENCY_RANGES["trot"]), FREQUENCY_RANGES["gallop"][1]]
    np.testing.assert_allclose(seg["previous_action"][:, 3], want_f, atol=1e-5)
    np.testing.assert_allclose(extras["selector"]["frequency"], want_f)
    assert set(k.split("/")[-1] for k in extras["log"] if k.startswith("/selector_reward/")) == \
        {"tracking", "survival", "decision", "safety", "cot"}


def test_stickiness_adds_kappa_to_the_previous_gaits_logit_in_training_and_export(tmp_path):
    from tensordict import TensorDict

    from multigait_control.training.selector_model import previous_gait_offset

    torch.manual_seed(2)
    cfg = SelectorObsConfig()
    off = previous_gait_offset(cfg)
    assert [k for k, _ in cfg.layout()][-1] == "previous_action" and off == cfg.obs_dim - 4
    plain = make_actor(cfg.obs_dim)
    sticky = make_actor(cfg.obs_dim, stickiness=3.0)
    sticky.load_state_dict(plain.state_dict())  # kappa is no parameter: same weights, same checkpoints
    x = torch.randn(8, cfg.obs_dim)
    prev = torch.randint(0, 3, (8,))
    x[:, off:off + 3] = torch.eye(3)[prev]
    td = TensorDict({"policy": x}, batch_size=[8])
    with torch.no_grad():
        a, b = plain(td), sticky(td)
    assert torch.allclose(b[:, :3] - a[:, :3], 3.0 * torch.eye(3)[prev])
    assert torch.allclose(b[:, 3:], a[:, 3:])
    # the training distribution sees the bias: the previous gait's probability rises
    sticky(td, stochastic_output=True)
    p_sticky = torch.softmax(sticky.distribution.params[0], -1).gather(1, prev[:, None])
    plain(td, stochastic_output=True)
    p_plain = torch.softmax(plain.distribution.params[0], -1).gather(1, prev[:, None])
    assert (p_sticky > p_plain).all()
    # the exported module carries it
    out = export_selector(sticky, cfg, {g: "0" * 64 for g in GAIT_NAMES}, {"iterations": 0}, tmp_path / "s.pt")
    loaded = LearnedSelector(out)
    assert loaded.metadata["stickiness"] == 3.0
    with torch.no_grad():
        assert torch.allclose(loaded.module(x)[:, :3], b[:, :3], atol=1e-5)


def test_selector_env_slews_a_step_as_the_stack_does():
    import numpy as np

    from multigait_control.training.selector_env import SelectorEnv, SelectorEnvConfig

    env = SelectorEnv(SelectorEnvConfig(num_envs=2, nthread=1, curriculum=False, randomize=False, command_noise=0.0,
                                        vx_range=(0.3, 0.3), yaw_range=(0.0, 0.0), segment_probs=(1.0, 0.0, 0.0),
                                        projectile_rate=0.0, command_accel=1.0))
    p = env.profile
    p.v0[:], p.v1[:], p.dur[:] = 2.3, 2.3, 1e9  # a step to 2.3 m/s: the command ramps at 1 m/s^2
    env.env.episode_length_buf[:] = 5  # mid-episode, so no reset restarts the profile
    seen = []
    for _ in range(2):
        env.step(torch.tensor([[1.0, 0.0]] * 2))
        seen.append(env.base_command[0, 0])
    dt = 10 * env.env.cfg.control_dt
    assert np.allclose(seen, [0.3 + dt, 0.3 + 2 * dt], atol=1e-9)
    assert np.allclose(env.env.command[:, 0], env.base_command[:, 0])  # no noise: the policies see it


def test_selector_env_holds_sampled_decisions_through_its_filter():
    import numpy as np

    from multigait_control.core.selection import DecisionFilterConfig
    from multigait_control.training.selector_env import SelectorEnv, SelectorEnvConfig

    held = DecisionFilterConfig(min_dwell_s=0.6, frequency_smoothing=0.5)  # 3 decisions
    env = SelectorEnv(SelectorEnvConfig(num_envs=2, nthread=1, curriculum=False, randomize=False, command_noise=0.0,
                                        vx_range=(0.5, 0.5), projectile_rate=0.0, decisions=held))
    env.env.episode_length_buf[:] = 5  # mid-episode, so no reset restarts the decisions
    trot_lo, trot_hi = FREQUENCY_RANGES["trot"]
    gaits, freqs = [], []
    for a in ([1.0, -1.0], [2.0, 0.0], [2.0, 1.0], [2.0, 0.0], [2.0, 0.0]):
        _, _, _, extras = env.step(torch.tensor([a, a]))
        gaits.append(int(extras["selector"]["gait"][0]))
        freqs.append(float(extras["selector"]["frequency"][0]))
    # the first decision is free (a fresh episode starts in Table 5's gait); then the trot is held
    # for 3 decisions, its frequency half-way towards the action's u in the trot's range each time
    assert gaits == [1, 1, 1, 2, 2]
    assert freqs[0] == trot_lo
    assert np.isclose(freqs[1], trot_lo + 0.5 * (np.mean([trot_lo, trot_hi]) - trot_lo))
    assert np.isclose(freqs[2], freqs[1] + 0.5 * (trot_hi - freqs[1]))
    assert np.isclose(freqs[3], np.mean(FREQUENCY_RANGES["gallop"]))  # a switch takes the action's frequency
    obs = env.get_observations()["policy"].numpy()
    np.testing.assert_allclose(obs[0, -4:], [0, 0, 1, freqs[-1]], atol=1e-5)  # the held decision is observed
    with pytest.raises(ValueError, match="selector step"):
        SelectorEnv(SelectorEnvConfig(num_envs=1, nthread=1, curriculum=False, randomize=False,
                                      decisions=DecisionFilterConfig(period_s=0.1)))
