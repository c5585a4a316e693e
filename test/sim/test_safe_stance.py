"""The sim core's safe stance: a robot whose controller goes silent mid-stride stays up."""

import mujoco
import numpy as np
import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.core.policy_runner import PolicyRunner
from multigait_msgs_py import robot
from multigait_msgs_py.codec import GaitCommand
from multigait_sim.core import SimConfig, Simulator


def _tilt_deg(quat):
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, quat)
    return float(np.degrees(np.arccos(np.clip(m[8], -1.0, 1.0))))


def test_stance_ramps_targets_without_a_jump_and_set_target_leaves_it():
    sim = Simulator(SimConfig())
    bent = robot.DEFAULT_JOINT_POS + 0.3
    sim.set_target(bent)
    sim.step_control()
    sim.enter_stance()
    sim.step()
    assert np.abs(sim.target - bent).max() < 0.3 * 0.01 and sim.in_stance  # 1 ms of the 0.3 s ramp
    assert sim.model.actuator_biasprm[sim.ids.actuator[0], 2] == pytest.approx(-sim.config.stance_kd)
    assert sim.model.actuator_gainprm[sim.ids.actuator[0], 0] == pytest.approx(sim.config.stance_kp)
    for _ in range(1100):
        sim.step()
    pose = sim.config.stance_pose()
    np.testing.assert_allclose(sim.target, pose)
    # crouched: thighs +c, calves -2c
    np.testing.assert_allclose(pose[1::3] - robot.DEFAULT_JOINT_POS[1::3], sim.config.stance_crouch)
    np.testing.assert_allclose(pose[2::3] - robot.DEFAULT_JOINT_POS[2::3], -2 * sim.config.stance_crouch)
    sim.set_target(bent)
    assert not sim.in_stance
    assert sim.model.actuator_biasprm[sim.ids.actuator[0], 2] == pytest.approx(-sim.config.pd.kd)
    assert sim.model.actuator_gainprm[sim.ids.actuator[0], 0] == pytest.approx(sim.config.pd.kp)


@pytest.mark.parametrize("gait, frequency, seed", [("trot", 2.4, 1), ("trot", 2.4, 2), ("trot", 2.4, 3),
                                                    ("trot", 1.2, 4), ("walk", 1.6, 5)])
def test_a_trotting_robot_whose_commands_stop_stays_up_in_the_stance(gait, frequency, seed):
    path = REPO / "policies" / f"{gait}.pt"
    if not path.exists():
        pytest.skip(f"no trained {gait}")
    pol = load_policy(path, gait=gait)
    sim = Simulator(SimConfig(seed=seed, joint=trained_joint_dynamics(pol.metadata)))
    runner = PolicyRunner({gait: pol})
    cmd = GaitCommand.for_gait(gait, frequency)
    for _ in range(150 + 7 * seed):  # 3 s at 0.6 m/s, stopped at some point of the stride
        r = sim.readings()
        sim.set_target(runner.tick(r.q, r.qd, r.base_quat, r.ang_vel_b, np.array([0.6, 0.0, 0.0]), cmd).target)
        sim.step_control()
    sim.enter_stance()
    heights, tilts = [], []
    for _ in range(3000):
        sim.step()
        r = sim.readings()
        heights.append(r.base_pos[2])
        tilts.append(_tilt_deg(r.base_quat))
    # (holding the last target instead, the first recipe's trot fell in 4 of 5 such tries: trunk at 0.06 m)
    assert min(heights) > 0.15 and max(tilts) < 30.0, (min(heights), max(tilts))
