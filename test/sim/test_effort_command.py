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


def test_latency_delays_every_torque_of_a_fast_stream():
    sim = Simulator(SimConfig(latency_ms=5.0))
    applied = []
    for k in range(30):  # a new torque every step: each lands 5 steps later, none is lost
        sim.set_command(effort=np.full(12, 0.1 * k))
        sim.step()
        applied.append(sim.readings().tau[0])
    np.testing.assert_allclose(applied[5:], 0.1 * np.arange(25), atol=1e-9)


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


def _parse(position, effort, names=robot.JOINT_NAMES):
    """SimNode._on_command on a stand-in node: what it queues, or the rejection."""
    import threading
    from types import SimpleNamespace

    from multigait_sim.sim import SimNode

    rejected = []
    shell = SimpleNamespace(_lock=threading.Lock(), _cmd_event=threading.Event(), _pending=None,
                            _reject=rejected.append)
    msg = SimpleNamespace(position=list(position), effort=list(effort), name=list(names),
                          header=SimpleNamespace(stamp=SimpleNamespace(sec=1, nanosec=500_000_000)))
    SimNode._on_command(shell, msg)
    return shell._pending, rejected


def test_sim_node_reads_effort_only_targets_only_and_both():
    eff = np.arange(12.0)
    (stamp, pos, effort), _ = _parse([], eff)
    assert stamp == 1.5 and pos is None
    np.testing.assert_array_equal(effort, eff)
    (_, pos, effort), _ = _parse(robot.DEFAULT_JOINT_POS, [])
    np.testing.assert_array_equal(pos, robot.DEFAULT_JOINT_POS)
    assert effort is None
    names = list(reversed(robot.JOINT_NAMES))
    (_, pos, effort), _ = _parse(robot.DEFAULT_JOINT_POS[::-1], eff[::-1], names)
    np.testing.assert_array_equal(pos, robot.DEFAULT_JOINT_POS)  # reordered by name
    np.testing.assert_array_equal(effort, eff)
    for bad in (([], []), ([], eff[:11]), ([], np.full(12, np.inf)), (robot.DEFAULT_JOINT_POS, eff[:3])):
        pending, rejected = _parse(*bad)
        assert pending is None and len(rejected) == 1
