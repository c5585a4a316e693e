"""The MPC's closed-form leg kinematics against the MuJoCo model and finite differences."""

import mujoco
import numpy as np
import pytest

from multigait_control.mpc.controller import euler_zyx, quat_to_matrix
from multigait_control.mpc.kinematics import gravity_torques, leg_kinematics
from multigait_sim.core import SimConfig, Simulator


@pytest.fixture(scope="module")
def sim():
    return Simulator(SimConfig())


def _poses(sim, n=4, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = sim.readings().q + rng.uniform(-0.4, 0.4, 12)
        quat = rng.normal(size=4)
        yield q, quat / np.linalg.norm(quat)


def test_feet_match_the_model_sites(sim):
    m, d = sim.model, sim.data
    for q, quat in _poses(sim):
        d.qpos[sim.ids.qpos_adr] = q
        d.qpos[3:7] = quat
        mujoco.mj_kinematics(m, d)
        rot = d.xmat[sim.ids.trunk_body].reshape(3, 3)
        in_trunk = (sim.foot_positions() - d.xpos[sim.ids.trunk_body]) @ rot
        np.testing.assert_allclose(leg_kinematics(q)[0], in_trunk, atol=1e-12)
    sim.reset()


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(1)
    eps = 1e-6
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 12) + np.tile([0.0, 0.9, -1.6], 4)
        jac = leg_kinematics(q)[1]
        for j in range(12):
            dq = np.zeros(12)
            dq[j] = eps
            col = (leg_kinematics(q + dq)[0] - leg_kinematics(q - dq)[0]) / (2 * eps)
            leg = j // 3
            np.testing.assert_allclose(col[leg], jac[leg, :, j % 3], atol=1e-8)
            others = np.delete(col, leg, axis=0)
            assert np.abs(others).max() < 1e-12  # a joint moves its own foot only


def test_gravity_torques_match_the_model(sim):
    m, d = sim.model, sim.data
    for q, quat in _poses(sim, seed=2):
        d.qpos[sim.ids.qpos_adr] = q
        d.qpos[3:7] = quat
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        g_b = quat_to_matrix(quat).T @ m.opt.gravity
        # At rest MuJoCo's bias force on a leg joint is the torque that holds it against gravity.
        np.testing.assert_allclose(gravity_torques(q, g_b), d.qfrc_bias[sim.ids.dof_adr], atol=1e-9)
    sim.reset()


def test_euler_angles_round_trip():
    roll, pitch, yaw = 0.1, -0.2, 2.5
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    rot = rz @ ry @ rx
    np.testing.assert_allclose(euler_zyx(rot), [roll, pitch, yaw], atol=1e-12)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    np.testing.assert_allclose(quat_to_matrix(quat), rot, atol=1e-12)
