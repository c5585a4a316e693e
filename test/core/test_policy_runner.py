"""Policy artifacts: metadata checks, the runner, TorchScript export."""

import json

import numpy as np
import pytest
import torch

from multigait_control.core.policy_file import PolicyConfig, PolicyIncompatible, load_policy, load_policy_dir
from multigait_control.core.policy_runner import PolicyRunner, hold_pose
from multigait_control.testing.untrained import make_actor, write_policy, write_policy_dir
from multigait_msgs_py import robot
from multigait_msgs_py.codec import GaitCommand
from multigait_sim.pd import PDConfig


def test_missing_policies_are_named(tmp_path):
    write_policy(tmp_path / "trot.pt", "trot")
    with pytest.raises(PolicyIncompatible, match=r"walk\.pt, gallop\.pt"):
        load_policy_dir(tmp_path)


def test_not_torchscript(tmp_path):
    (tmp_path / "trot.pt").write_bytes(b"not a policy")
    with pytest.raises(PolicyIncompatible, match="not a TorchScript policy"):
        load_policy(tmp_path / "trot.pt")


def test_no_metadata(tmp_path):
    m = torch.jit.script(make_actor().as_jit())
    torch.jit.save(m, str(tmp_path / "trot.pt"))
    with pytest.raises(PolicyIncompatible, match="no metadata"):
        load_policy(tmp_path / "trot.pt")


@pytest.mark.parametrize(
    "override, field",
    [
        ({"joint_names": list(reversed(robot.JOINT_NAMES))}, "joint_names"),
        ({"action_scale": 0.5}, "action_scale"),
        ({"control_dt": 0.01}, "control_dt"),
        ({"observation": {"layout": [["proprio", 30]], "history_length": 10}}, "observation"),
        ({"default_joint_pos": [0.0] * 12}, "default_joint_pos"),
    ],
)
def test_incompatible_metadata_says_what_differs(tmp_path, override, field):
    write_policy(tmp_path / "trot.pt", "trot", **override)
    with pytest.raises(PolicyIncompatible, match=field):
        load_policy(tmp_path / "trot.pt")


def test_wrong_gait_in_file(tmp_path):
    write_policy(tmp_path / "walk.pt", "trot")
    with pytest.raises(PolicyIncompatible, match="is a 'trot' policy"):
        load_policy(tmp_path / "walk.pt", gait="walk")


def test_scripted_matches_eager(tmp_path):
    actor = make_actor(seed=3)
    actor.eval()
    jit = torch.jit.script(actor.as_jit())
    x = torch.randn(5, 803)
    from tensordict import TensorDict

    td = TensorDict({"policy": x[:, :53], "history": x[:, 53:]}, batch_size=[5])
    with torch.no_grad():
        eager = actor(td)
        scripted = jit(x)
    torch.testing.assert_close(eager, scripted, rtol=1e-5, atol=1e-6)
    v = jit.estimate_velocity(x)
    assert v.shape == (5, 3)


def test_runner_blends_and_clamps(tmp_path):
    pols = load_policy_dir(write_policy_dir(tmp_path))
    runner = PolicyRunner(pols)
    args = (robot.DEFAULT_JOINT_POS, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0, 0]))
    res_walk = runner.tick(*args, GaitCommand.for_gait("walk"))
    runner.reset()
    res_trot = runner.tick(*args, GaitCommand.for_gait("trot"))
    runner.reset()
    from multigait_msgs_py.gait_table import GAITS

    blend = GaitCommand(np.array([0.5, 0.5, 0.0]), GAITS["walk"].theta())
    res_blend = runner.tick(*args, blend)
    # Eq. 5 with the same observation: the blend's action is the mean of the two
    # (the phase signal differs between walk and trot, so compare on walk's theta).
    runner.reset()
    trot_on_walk_theta = runner.tick(*args, GaitCommand(np.array([0.0, 1.0, 0.0]), GAITS["walk"].theta()))
    np.testing.assert_allclose(res_blend.action, 0.5 * (res_walk.action + trot_on_walk_theta.action), atol=1e-5)
    for r in (res_walk, res_trot, res_blend):
        assert np.all(r.target >= robot.JOINT_LOWER) and np.all(r.target <= robot.JOINT_UPPER)


def test_targets_ramp_in_from_the_nominal_pose_after_a_start(tmp_path):
    pols = load_policy_dir(write_policy_dir(tmp_path))
    args = (robot.DEFAULT_JOINT_POS, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0, 0]),
            GaitCommand.for_gait("trot"))
    ramped = PolicyRunner(pols)
    unramped = PolicyRunner(pols, PolicyConfig(start_ramp_s=0.0))
    n = int(round(PolicyConfig().start_ramp_s / PolicyConfig().control_dt))
    for k in range(1, n + 3):
        a, b = ramped.tick(*args), unramped.tick(*args)
        np.testing.assert_allclose(a.action, b.action)  # the policy itself is not touched
        share = min(k / n, 1.0)
        np.testing.assert_allclose(a.target - robot.DEFAULT_JOINT_POS, share * (b.target - robot.DEFAULT_JOINT_POS),
                                   atol=1e-12)
    ramped.reset()  # a restart ramps again
    unramped.reset()
    first, b0 = ramped.tick(*args), unramped.tick(*args)
    np.testing.assert_allclose(first.target - robot.DEFAULT_JOINT_POS, (b0.target - robot.DEFAULT_JOINT_POS) / n,
                               atol=1e-12)


def test_start_ramp_begins_at_the_measured_pose(tmp_path):
    """Taking over from the sim's crouched stance: the first target is 1/n of the way from there."""
    from multigait_sim.core import SimConfig

    pols = load_policy_dir(write_policy_dir(tmp_path))
    crouched = SimConfig().stance_pose()
    assert np.abs(crouched - robot.DEFAULT_JOINT_POS).max() > 0.4
    args = (crouched, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0, 0]),
            GaitCommand.for_gait("trot"))
    ramped, unramped = PolicyRunner(pols), PolicyRunner(pols, PolicyConfig(start_ramp_s=0.0))
    n = int(round(PolicyConfig().start_ramp_s / PolicyConfig().control_dt))
    first, b0 = ramped.tick(*args), unramped.tick(*args)
    np.testing.assert_allclose(first.target, crouched + (b0.target - crouched) / n, atol=1e-12)
    assert np.abs(first.target - crouched).max() < 0.1


def test_non_finite_policy_output_holds_the_measured_joints(tmp_path):
    pols = load_policy_dir(write_policy_dir(tmp_path))
    runner = PolicyRunner(pols)
    q = robot.DEFAULT_JOINT_POS + 0.1  # mid-stride, away from the nominal pose
    q[0] = np.nan  # a NaN observation makes the network output NaN
    res = runner.tick(q, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0.0, 0.0]),
                      GaitCommand.for_gait("trot"))
    assert res.safe and "not finite" in res.reason
    expected = robot.DEFAULT_JOINT_POS + 0.1
    expected[0] = robot.DEFAULT_JOINT_POS[0]  # the unreadable joint falls back to its nominal angle
    np.testing.assert_allclose(res.target, expected, atol=1e-12)


def test_targets_lie_within_the_policys_trained_margin(tmp_path):
    """A policy trained with free targets gets them past the joint limits; one trained with
    clipped targets (every file without a margin in its metadata) gets them clipped, and so does
    any blend with it."""
    import torch

    pols = load_policy_dir(write_policy_dir(tmp_path))
    for p in pols.values():
        p.module = lambda x: torch.full((1, 12), 8.0)  # asks 2 rad past the default pose
    pols["trot"].metadata["pd"]["target_margin"] = 2.5
    del pols["walk"].metadata["pd"]
    runner = PolicyRunner(pols)
    args = (robot.DEFAULT_JOINT_POS, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0, 0]))
    from multigait_msgs_py.gait_table import GAITS

    def settled(cmd):
        runner.reset()
        for _ in range(40):  # past the start ramp
            r = runner.tick(*args, cmd)
        return r.target

    np.testing.assert_allclose(settled(GaitCommand.for_gait("trot")),
                               np.minimum(robot.DEFAULT_JOINT_POS + 2.0, robot.JOINT_UPPER + 2.5))
    assert np.any(settled(GaitCommand.for_gait("trot")) > robot.JOINT_UPPER)
    clipped = np.minimum(robot.DEFAULT_JOINT_POS + 2.0, robot.JOINT_UPPER)
    np.testing.assert_allclose(settled(GaitCommand.for_gait("walk")), clipped)
    blend = GaitCommand(np.array([0.5, 0.5, 0.0]), GAITS["trot"].theta())
    np.testing.assert_allclose(settled(blend), clipped)


def test_actions_are_clipped_as_in_training(tmp_path):
    """An action past +-pd.action_clip asks no more than the clip, in the target and in the
    last action the next observation carries, as training's environment does."""
    pols = load_policy_dir(write_policy_dir(tmp_path))
    pols["trot"].module = lambda x: torch.full((1, 12), 20.0)
    pols["trot"].metadata["pd"]["target_margin"] = 2.5
    runner = PolicyRunner({"trot": pols["trot"]})
    args = (robot.DEFAULT_JOINT_POS, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.array([0.5, 0, 0]))
    for _ in range(40):  # past the start ramp
        r = runner.tick(*args, GaitCommand.for_gait("trot"))
    clip = PDConfig().action_clip
    np.testing.assert_allclose(r.action, clip)
    np.testing.assert_allclose(r.target, robot.DEFAULT_JOINT_POS + PDConfig().action_scale * clip)
    np.testing.assert_allclose(runner.last_action, clip)


def test_hold_pose_clips_to_the_joint_limits():
    q = robot.JOINT_UPPER + 0.5
    np.testing.assert_array_equal(hold_pose(q), robot.JOINT_UPPER)
    np.testing.assert_array_equal(hold_pose(robot.JOINT_LOWER - 1.0), robot.JOINT_LOWER)


def test_metadata_records_training_provenance(tmp_path):
    p = load_policy(write_policy(tmp_path / "gallop.pt", "gallop"))
    assert p.metadata["gait"] == "gallop"
    assert p.metadata["gait_params"]["duty_cycle"] == 0.75
    assert p.metadata["pd"] == {"kp": 20.0, "kd": 0.5, "target_margin": 0.0}
    assert p.metadata["obs_dim"] == PolicyConfig().obs.obs_dim
    json.dumps(p.metadata)


def test_switch_blend_cross_fades_the_weights_per_tick_and_restarts_from_where_it_was(tmp_path):
    pols = load_policy_dir(write_policy_dir(tmp_path))
    walk, trot, gallop = np.eye(3)
    runner = PolicyRunner(pols, PolicyConfig(switch_blend_s=0.06))  # 3 ticks of 20 ms
    assert np.array_equal(runner.blend_weights(walk), walk)  # the first command: no fade
    assert np.array_equal(runner.blend_weights(walk), walk)
    got = [runner.blend_weights(trot) for _ in range(5)]
    np.testing.assert_allclose(got, [[0.75, 0.25, 0], [0.5, 0.5, 0], [0.25, 0.75, 0], trot, trot])
    runner.blend_weights(walk)  # back to the walk: 0.25 of the way from trot
    mid = runner.blend_weights(gallop)  # a change mid-fade fades on from where that one was
    np.testing.assert_allclose(mid, 0.75 * np.array([0.25, 0.75, 0.0]) + 0.25 * gallop)
    runner.reset()
    assert np.array_equal(runner.blend_weights(gallop), gallop)
    plain = PolicyRunner(pols, PolicyConfig(switch_blend_s=0.0))
    plain.blend_weights(walk)
    assert np.array_equal(plain.blend_weights(trot), trot)  # 0: the paper's discrete switch
    default = PolicyRunner(pols)  # 0.3 s: 15 ticks of the fade
    default.blend_weights(walk)
    np.testing.assert_allclose(default.blend_weights(trot), [15 / 16, 1 / 16, 0])


def test_switch_blend_runs_both_policies_in_the_fade(tmp_path):
    pols = load_policy_dir(write_policy_dir(tmp_path))
    q, z = robot.DEFAULT_JOINT_POS.copy(), np.zeros(3)
    quat, cmd = np.array([1.0, 0, 0, 0]), np.array([0.5, 0, 0])
    cfg = PolicyConfig(start_ramp_s=0.0, switch_blend_s=0.04)
    a, b = PolicyRunner(pols, cfg), PolicyRunner(pols, PolicyConfig(start_ramp_s=0.0, switch_blend_s=0.0))
    walk, trot = GaitCommand.for_gait("walk"), GaitCommand.for_gait("trot")
    for r in (a, b):
        r.tick(q, np.zeros(12), quat, z, cmd, walk)
    # one tick into a fade of two ticks: a third of the way from the walk's action to the trot's
    faded = a.tick(q, np.zeros(12), quat, z, cmd, trot).action
    hard = b.tick(q, np.zeros(12), quat, z, cmd, trot).action
    assert not np.allclose(faded, hard)
    c = PolicyRunner(pols, PolicyConfig(start_ramp_s=0.0, switch_blend_s=0.0))
    c.tick(q, np.zeros(12), quat, z, cmd, walk)
    mixed = GaitCommand(np.array([2 / 3, 1 / 3, 0.0]), trot.theta)
    np.testing.assert_allclose(faded, c.tick(q, np.zeros(12), quat, z, cmd, mixed).action, rtol=1e-6, atol=1e-9)


def test_a_policy_trained_with_the_gait_frequency_gets_it_after_its_last_action(tmp_path):
    from multigait_control.core.observation import ObservationBuilder, gravity_in_body, proprio_state

    write_policy_dir(tmp_path)
    write_policy(tmp_path / "walk.pt", "walk", seed=7, frequency_input=True)
    pols = load_policy_dir(tmp_path)  # a mixed set loads: the frequency input may differ
    assert pols["walk"].frequency_input and not pols["trot"].frequency_input
    cfg = PolicyConfig(start_ramp_s=0.0)
    q, quat, cmd = robot.DEFAULT_JOINT_POS.copy(), np.array([1.0, 0, 0, 0]), np.array([0.3, 0, 0])
    for gait, period in (("walk", 1 / 0.8), ("walk", 1 / 1.6), ("trot", 1 / 2.4)):
        g = GaitCommand.for_gait(gait)
        theta = g.theta.copy()
        theta[8:12] = period
        res = PolicyRunner(pols, cfg).tick(q, np.zeros(12), quat, np.zeros(3), cmd, GaitCommand(g.weights, theta))
        s = proprio_state(gravity_in_body(quat[None]), np.zeros((1, 3)), q[None], np.zeros((1, 12)), cfg.obs)
        builder = ObservationBuilder(1, cfg.obs)
        builder.reset(np.array([0]), s)
        x = builder.build(s, cmd[None], res.signal[None], np.zeros((1, 12)))
        if gait == "walk":
            x = np.concatenate([x[:, :53], [[1.0 / period]], x[:, 53:]], axis=1)
        with torch.no_grad():
            want = pols[gait].module(torch.as_tensor(x, dtype=torch.float32))[0].numpy()
        np.testing.assert_allclose(res.action, want, rtol=1e-5, atol=1e-6)
