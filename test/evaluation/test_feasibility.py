"""The batched feasibility evaluation, on an untrained policy for a few seconds."""

import numpy as np
import pytest
import torch

from multigait_control.core.policy_file import load_policy
from multigait_control.evaluation.feasibility import evaluate_commands, feasible_range, flat_ground_size
from multigait_control.testing.untrained import write_policy


def test_evaluation_runs_and_measures(tmp_path):
    p = load_policy(write_policy(tmp_path / "trot.pt", "trot"), gait="trot")
    cmds = np.array([0.0, 0.5, 1.0])
    r = evaluate_commands(p.module, "trot", 1.2, cmds, duration=2.0, nthread=1)
    assert r["command"] == [0.0, 0.5, 1.0]
    assert r["physics_substeps"] == 4
    for key in ("failure_rate", "tracking_rmse", "contact_error", "cot"):
        assert len(r[key]) == 3 and np.all(np.isfinite(r[key])), key
    # An untrained policy stands roughly still: its tracking error grows with the command.
    assert r["tracking_rmse"][2] > r["tracking_rmse"][0] + 0.5
    # Standing on four feet against a trot schedule: about half the contacts are wrong.
    assert 0.3 < np.mean(r["contact_error"]) < 0.7
    assert np.mean(r["contact_error_per_leg"], axis=1) == pytest.approx(r["contact_error"], abs=1e-4)
    assert r["body_contact_share"] == [0.0, 0.0, 0.0]  # it stands on its feet


def test_feasible_range_is_longest_passing_run():
    r = {"command": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], "failure_rate": [0, 0, 0, 0, 0, 1],
         "tracking_rmse": [0.5, 0.1, 0.1, 0.1, 0.5, 0.1], "contact_error": [0.1] * 6}
    assert feasible_range(r) == (0.1, 0.3)
    r["failure_rate"] = [1] * 6
    assert feasible_range(r) is None


def test_evaluation_ground_outlasts_the_fastest_run():
    # A 40 s sweep to 3 m/s covers 120 m; on the old 60 m square every run above about
    # 0.8 m/s walked off the height field once and counted as a fall.
    edge = flat_ground_size(np.array([0.0, 1.5, 3.0]), 41.0)
    assert edge / 2 >= 3.0 * 41.0 + 1.0


def test_robot_off_the_flat_ground_falls():
    """Why the ground must be sized: past the height field's edge there is no floor."""
    import torch

    from multigait_control.training.env import EnvConfig, GaitEnv

    cfg = EnvConfig(gait="trot", num_envs=2, num_models=1, nthread=1, randomize=False, curriculum=False,
                    projectile_rate=0.0, init_noise=0.0, flat_size=10.0, seed=3)
    env = GaitEnv(cfg)
    env.reset_idx(np.arange(2), first=True)
    env.state[0, 1] = 3.0   # inside the 5 m half edge
    env.state[1, 1] = 7.0   # beyond it
    fell = np.zeros(2, bool)
    for _ in range(25):
        _, _, _, extras = env.step(torch.zeros(2, 12))
        fell |= extras["eval"]["fell"]
    assert not fell[0] and fell[1]


def test_physics_dt_must_divide_the_policy_period(capsys):
    from multigait_control.evaluation.feasibility import main

    with pytest.raises(SystemExit) as e:
        main(["trot", "--physics-dt", "0.003"])
    assert e.value.code == 2
    assert "must divide control_dt" in capsys.readouterr().err


def test_the_environment_refuses_a_step_that_does_not_divide_the_policy_period():
    from multigait_control.training.env import EnvConfig, GaitEnv
    from multigait_sim.core import SimConfig, Simulator
    from multigait_sim.pd import substeps

    assert substeps(0.005, 0.02) == 4 and substeps(0.001, 0.02) == 20
    for bad in (0.003, 0.0, -0.005, 0.03):
        with pytest.raises(ValueError, match="must divide"):
            substeps(bad, 0.02)
    with pytest.raises(ValueError, match="must divide"):
        GaitEnv(EnvConfig(num_envs=1, nthread=1, physics_dt=0.003, curriculum=False))
    with pytest.raises(ValueError, match="must divide"):  # the 1 kHz core takes its count from the same rule
        Simulator(SimConfig(timestep=0.003))


def test_evaluation_at_1khz_steps_the_physics_at_1ms(tmp_path):
    """The paper's PD runs at 1 kHz: the sweep can evaluate a policy on that step too."""
    p = load_policy(write_policy(tmp_path / "trot.pt", "trot"), gait="trot")
    r = evaluate_commands(p.module, "trot", 1.2, np.array([0.0]), duration=1.5, nthread=1, physics_dt=0.001)
    assert r["physics_substeps"] == 20
    assert np.all(np.isfinite(r["cot"])) and r["failure_rate"] == [0.0]


class Recorder(torch.nn.Module):
    """A policy that stands (zero actions) and keeps every observation it is given."""

    def __init__(self):
        super().__init__()
        self.seen = []

    def forward(self, x):
        self.seen.append(x.clone())
        return torch.zeros(x.shape[0], 12)


@pytest.mark.parametrize("noise", [True, False, None])
def test_the_sweep_can_give_the_policy_exact_observations(noise):
    """Without observation noise the policy sees what the stack's simulator gives: a robot spawned
    level reads gravity straight down in its first observation; with it, the training noise. The
    default (None here) is exact readings, which sim2sim's comparison with the stack relies on."""
    rec = Recorder()
    kw = {} if noise is None else {"obs_noise": noise}
    evaluate_commands(rec, "trot", 1.2, np.array([0.0, 0.5]), duration=1.2, nthread=1, **kw)
    gravity = rec.seen[0][:, 0:3].numpy()
    if noise:
        assert np.abs(gravity - [0.0, 0.0, -1.0]).max() > 1e-3
    else:
        assert gravity == pytest.approx(np.tile([0.0, 0.0, -1.0], (2, 1)), abs=1e-6)
