"""The convex MPC's ground-force QP on hand-checked stances."""

import numpy as np
import pytest

from multigait_control.mpc import srb
from multigait_control.mpc.config import MPCConfig
from multigait_msgs_py.robot import GRAVITY

MASS = 12.45
CFG = MPCConfig()
N = CFG.horizon
#: Contact points relative to the CoM (m): four feet symmetric under it.
FEET = np.array([[0.2, -0.14, -0.26], [0.2, 0.14, -0.26], [-0.2, -0.14, -0.26], [-0.2, 0.14, -0.26]])


def _solve(x_ref_change=None, contact=None, yaw=0.0, feet=FEET, cfg=CFG):
    qp = srb.ForceQP(N, cfg.mu, cfg.f_min, cfg.f_max, cfg.weight_force)
    x0 = np.zeros(srb.NX)
    x0[2], x0[5], x0[12] = yaw, 0.26, GRAVITY
    x_ref = np.tile(x0, (N, 1))
    if x_ref_change:
        for idx, val in x_ref_change.items():
            x_ref[:, idx] = val
    a = srb.state_matrix(yaw, cfg.dt)
    b = srb.input_matrices(yaw, np.tile(feet, (N, 1, 1)), MASS, np.diag(cfg.inertia), cfg.dt)
    w = srb.state_weights(cfg.weight_theta, cfg.weight_pos, cfg.weight_omega, cfg.weight_vel)
    c = np.ones((N, 4), bool) if contact is None else contact
    f = qp.solve(x0, x_ref, a, b, w, c)
    assert f is not None, qp.last_status
    return f


@pytest.mark.parametrize("yaw", [0.0, 1.2])
def test_standing_still_each_foot_carries_a_quarter_of_the_weight_vertically(yaw):
    feet = FEET @ srb.rot_z(yaw).T  # the same stance turned with the trunk
    f = _solve(yaw=yaw, feet=feet)
    np.testing.assert_allclose(f[0, :, 2], MASS * GRAVITY / 4, rtol=2e-3)
    assert np.abs(f[0, :, :2]).max() < 0.05


def test_a_lateral_acceleration_stays_inside_the_friction_cone():
    # 1 m/s sideways at once: more than the cone allows, so every stance force sits on its edge.
    f = _solve({10: 1.0})
    fz = f[..., 2]
    tol = 0.01 + 1e-3 * np.abs(fz)  # OSQP's tolerance (eps 1e-4 on the scaled problem): about 10 mN
    assert np.all(fz >= CFG.f_min - tol) and np.all(fz <= CFG.f_max + tol)
    assert np.all(np.abs(f[..., 0]) <= CFG.mu * fz + tol)
    assert np.all(np.abs(f[..., 1]) <= CFG.mu * fz + tol)
    assert f[0, :, 1].sum() > 0.9 * CFG.mu * f[0, :, 2].sum()  # it does push sideways, to the cone's edge
    assert np.all(f[0, :, 1] > -tol[0])


def test_swing_feet_get_no_force_and_the_stance_pair_carries_the_weight():
    contact = np.ones((N, 4), bool)
    contact[:, [1, 2]] = False  # a trot's FR + RL pair down
    f = _solve(contact=contact)
    assert np.abs(f[:, [1, 2]]).max() < 1e-3
    np.testing.assert_allclose(f[0, [0, 3], 2].sum(), MASS * GRAVITY, rtol=1e-2)


def test_a_forward_velocity_command_pushes_forward_and_loads_no_foot_past_f_max():
    f = _solve({9: 0.5})
    assert f[0, :, 0].sum() > 20.0
    assert f[..., 2].max() <= CFG.f_max + 1e-3


def test_condensed_prediction_matches_stepping_the_model():
    rng = np.random.default_rng(0)
    a = srb.state_matrix(0.3, 0.03)
    b = srb.input_matrices(0.3, rng.normal(0, 0.2, (N, 4, 3)), MASS, np.diag(CFG.inertia), 0.03)
    x0, u = rng.normal(size=srb.NX), rng.normal(0, 20, (N, srb.NU))
    aqp, bqp = srb.condensed(a, b)
    pred = (aqp @ x0 + bqp @ u.reshape(-1)).reshape(N, srb.NX)
    x = x0
    for k in range(N):
        x = a @ x + b[k] @ u[k]
        np.testing.assert_allclose(pred[k], x, atol=1e-9)


def test_config_refuses_a_slow_mpc():
    with pytest.raises(ValueError):
        MPCConfig(mpc_rate=10.0)
