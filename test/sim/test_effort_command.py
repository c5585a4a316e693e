"""Simulator.set_command: joint torques on /joint_command's effort (pure torque and feed-forward)."""

import numpy as np
import pytest

from multigait_msgs_py import robot
from multigait_sim.core import MODE_FEEDFORWARD, MODE_PD, MODE_TORQUE, SimConfig, Simulator
from multigait_sim.pd import PDConfig, pd_torque


def _step_tau(sim: Simulator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd) before one physics step and the torque the step applied."""
    r = sim.readings()
    sim.step()
    return r.q, r.qd, sim.readings().tau


def test_pure_torque_is_applied_as_is_without_the_pd():
    sim = Simulator(SimConfig())
    effort = np.linspace(-6.0, 6.0, 12)
    sim.set_command(effort=effort)
    assert sim.mode == MODE_TORQUE
    for _ in range(5):
        _, _, tau = _step_tau(sim)
        np.testing.assert_allclose(tau, effort, atol=1e-9)


def test_torque_is_clipped_at_the_limit():
    sim = Simulator(SimConfig())
    sim.set_command(effort=np.full(12, 100.0))
    _, _, tau = _step_tau(sim)
    np.testing.assert_allclose(tau, robot.TORQUE_LIMIT)
    target = robot.DEFAULT_JOINT_POS + 0.3
    sim.set_command(target, np.full(12, 30.0))  # the PD's share pushes the sum past the limit
    _, _, tau = _step_tau(sim)
    assert np.all(tau <= robot.TORQUE_LIMIT + 1e-9)
    np.testing.assert_allclose(tau, robot.TORQUE_LIMIT)


def test_feedforward_adds_to_the_pd_law_and_plain_targets_drop_it():
    sim = Simulator(SimConfig())
    target = robot.DEFAULT_JOINT_POS + 0.05
    ff = np.linspace(-2.0, 2.0, 12)
    sim.set_command(target, ff)
    assert sim.mode == MODE_FEEDFORWARD
    for _ in range(3):
        q, qd, tau = _step_tau(sim)
        np.testing.assert_allclose(tau, pd_torque(target, q, qd, PDConfig()) + ff, atol=1e-6)
    sim.set_target(target)
    assert sim.mode == MODE_PD
    q, qd, tau = _step_tau(sim)
    np.testing.assert_allclose(tau, pd_torque(target, q, qd, PDConfig()), atol=1e-6)


def test_effort_waits_for_the_latency_and_scales_with_motor_strength():
    sim = Simulator(SimConfig(latency_ms=3.0, motor_strength=1.1))
    effort = np.full(12, 4.0)
    sim.set_command(effort=effort)
    taus = [_step_tau(sim)[2] for _ in range(5)]
    for tau in taus[:3]:  # the PD of the standing pose still in force
        assert not np.allclose(tau, 1.1 * effort, atol=1e-3)
    for tau in taus[3:]:
        np.testing.assert_allclose(tau, 1.1 * effort, atol=1e-9)


def test_stance_and_reset_clear_the_effort():
    sim = Simulator(SimConfig())
    sim.set_command(effort=np.full(12, 3.0))
    sim.step()
    sim.enter_stance()
    assert sim.mode == MODE_PD
    _, _, tau = _step_tau(sim)
    assert not np.allclose(tau, 3.0, atol=0.5)
    sim.set_command(effort=np.full(12, 3.0))
    sim.reset()
    _, _, tau = _step_tau(sim)
    assert not np.allclose(tau, 3.0, atol=0.5)


def test_bad_commands_are_refused():
    sim = Simulator(SimConfig())
    with pytest.raises(ValueError):
        sim.set_command()
    with pytest.raises(ValueError):
        sim.set_command(effort=np.full(12, np.nan))
    with pytest.raises(ValueError):
        sim.set_command(robot.DEFAULT_JOINT_POS, np.zeros(11))
