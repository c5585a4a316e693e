"""evaluation.power's per-leg schedule report, on an untrained policy for two seconds."""

import numpy as np
import pytest

from multigait_control.core.phase import PhaseGenerator
from multigait_control.core.policy_file import load_policy
from multigait_control.evaluation.power import breakdown, format_breakdown, run_policy
from multigait_control.testing.untrained import write_policy
from multigait_msgs_py.codec import GaitCommand
from multigait_sim.core import SimConfig
from multigait_sim.dynamics import JointDynamics


@pytest.mark.parametrize("gait, stance", [("trot", 0.5), ("walk", 0.75)])
def test_schedule_is_the_gaits_and_a_standing_robot_misses_its_swings(tmp_path, gait, stance):
    path = write_policy(tmp_path / f"{gait}.pt", gait)
    b = breakdown(gait, 2.0, 0.0, str(path), settle=0.5, duration=2.0)
    sc = b["schedule"]
    # Four whole periods at 2 Hz: each leg is scheduled on the ground for its gait's stance share,
    # to the 50 Hz tick that samples the schedule (one tick is 0.04 of a 0.5 s period).
    assert sc["scheduled_ground_share"] == pytest.approx([stance] * 4, abs=0.045)
    # An untrained policy mostly stands on all four feet, so it is wrong about where it should swing.
    assert np.mean(sc["ground_share"]) > 0.8
    assert np.mean(sc["contact_error"]) == pytest.approx(1 - stance, abs=0.2)
    assert set(b["joint_limit_share"]) >= {"FR_calf_joint", "RL_hip_joint"}
    assert "landings per stride" in format_breakdown(b)


def test_run_records_the_schedule_each_tick_saw(tmp_path):
    """The recorded swing indicator is the phase generator's, tick by tick from the first, so a
    physics sample i belongs to tick i // steps_per_control."""
    policy = load_policy(write_policy(tmp_path / "gallop.pt", "gallop"), gait="gallop")
    run = run_policy(policy, "gallop", 2.5, 0.0, 1.0, JointDynamics())
    ref = PhaseGenerator(1, GaitCommand.for_gait("gallop", 2.5).theta)
    expected = []
    for _ in range(len(run["swing"])):
        expected.append(np.asarray(ref.swing()).reshape(-1) > 0.5)
        ref.step(SimConfig().control_period)
    assert np.array_equal(run["swing"], np.array(expected))
    assert len(run["t"]) == len(run["swing"]) * run["steps_per_control"] == 1000


def test_run_records_feet_in_the_heading_frame_and_the_gait_clock(tmp_path):
    policy = load_policy(write_policy(tmp_path / "trot.pt", "trot"), gait="trot")
    run = run_policy(policy, "trot", 2.0, 0.0, 1.0, JointDynamics())
    foot = run["foot"]
    assert foot.shape == (1000, 4, 3)
    # Standing: the feet are about a trunk height below the trunk origin, the front ones ahead.
    assert np.all(foot[-1, :, 2] < -0.15)
    assert np.all(foot[-1, :2, 0] > 0.1) and np.all(foot[-1, 2:, 0] < -0.1)
    # The clock starts at 0 and advances 20 ms x 2 Hz per tick.
    assert run["clock"][:3] == pytest.approx([0.0, 0.04, 0.08])
    assert abs(run["pitch"][-1]) < 0.2
    b = breakdown("trot", 2.0, 0.0, str(tmp_path / "trot.pt"), settle=0.5, duration=1.0)
    assert len(b["phase_profile"]["phase"]) == 20
    assert len(b["geometry"]["touchdown_x"]) == 4


def test_support_adds_up_to_the_weight_of_a_standing_robot(tmp_path):
    """Standing still, the four feet carry the robot's weight between them and the trunk neither
    rises nor sinks, bin by bin; the profile prints each foot's force."""
    from multigait_control.evaluation.power import format_profile

    b = breakdown("trot", 2.0, 0.0, str(write_policy(tmp_path / "trot.pt", "trot")), settle=1.0, duration=1.0)
    sup = b["support"]
    assert sum(sup["weight_share"]) == pytest.approx(1.0, abs=0.05)
    assert all(0.1 < s < 0.4 for s in sup["weight_share"])
    assert all(p >= m > 0 for p, m in zip(sup["peak_force_n"], sup["mean_force_n"], strict=True))
    prof = b["phase_profile"]
    assert np.abs(np.array(prof["vertical_speed"])).max() < 0.05
    assert np.array(prof["foot_force"]).shape == (20, 4)
    # Nothing but the feet touches the ground, and the default pose asks for nothing past a stop.
    assert np.array(prof["body_force"]).shape == (20, 5) and np.abs(prof["body_force"]).max() == 0.0
    assert set(b["target_beyond_range"]["share"].values()) == {0.0}
    table = format_profile(b)
    assert "force FR/FL/RR/RL" in table and "thighs FR/FL/RR/RL, trunk" in table and len(table.splitlines()) == 21
    assert "targets asked past the joint range" in format_breakdown(b)
