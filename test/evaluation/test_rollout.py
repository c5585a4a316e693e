"""evaluation.rollout: the evaluations' 1 kHz loop is the readings -> tick -> target -> physics
sequence the nodes run, tick for tick."""

import numpy as np
from conftest import REPO

from multigait_control.core.policy_file import load_policy_dir, trained_joint_dynamics
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.evaluation.rollout import Rollout
from multigait_msgs_py.codec import GaitCommand
from multigait_sim.core import SimConfig, Simulator


def make() -> tuple[Simulator, PolicyRunner]:
    pols = load_policy_dir(REPO / "policies", gaits=("trot",))
    return Simulator(SimConfig(seed=0, joint=trained_joint_dynamics(pols["trot"].metadata))), PolicyRunner(pols)


def test_step_is_the_nodes_sequence_and_physics_yields_each_millisecond():
    cmd, gait = np.array([0.5, 0.0, 0.0]), GaitCommand.for_gait("trot", 1.2)
    sim, runner = make()
    by_hand = []
    for _ in range(15):
        r = sim.readings()
        sim.set_target(runner.tick(r.q, r.qd, r.base_quat, r.ang_vel_b, cmd, gait).target)
        sim.step_control()
        by_hand.append(sim.readings().q.copy())
    loop = Rollout(*make())
    assert abs(loop.dt - 0.02) < 1e-12
    looped = [loop.step(cmd, gait)[1].q.copy() for _ in range(15)]
    np.testing.assert_array_equal(by_hand, looped)
    loop.reset()
    assert loop.sim.time == 0.0
    loop.tick(cmd, gait)
    times = [r.time for r in loop.physics()]
    assert len(times) == loop.sim.steps_per_control and np.allclose(np.diff(times), times[0])
