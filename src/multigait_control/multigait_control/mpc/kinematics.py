"""Leg kinematics of the A1 in closed form: foot positions and Jacobians in the trunk frame.

Why closed form and not MuJoCo's mj_jacSite: the MPC node sees only /joint_states and
/odom, not the simulator's MjData, so the controller needs kinematics of its own; one
code path then serves the node and the ROS-free rollout. The figures are those of
models/a1.xml (shared/robot/a1_facts.md); test/mpc/test_kinematics.py checks the result
against the MuJoCo model's foot sites and the Jacobian against finite differences.

Per leg (FR, FL, RR, RL; joints hip about x, thigh about y, calf about y), the foot centre
in the trunk frame is
    p = h + Rx(q_hip) (x, l, z),  x = -L1 sin(q_t) - L2 sin(q_t + q_c),  z = -L1 cos(q_t) - L2 cos(q_t + q_c),
with h the hip joint's offset and l the thigh joint's lateral offset (+ left, - right).
"""

from __future__ import annotations

import numpy as np

from multigait_msgs_py.robot import CALF_LENGTH, LEGS, THIGH_LENGTH

#: Hip joints in the trunk frame (m), FR, FL, RR, RL (models/a1.xml).
HIP_OFFSETS = np.array([[0.183, -0.047, 0.0], [0.183, 0.047, 0.0], [-0.183, -0.047, 0.0], [-0.183, 0.047, 0.0]])
#: Thigh joint's lateral offset from the hip joint (m), FR, FL, RR, RL.
THIGH_OFFSETS = np.array([-0.08505, 0.08505, -0.08505, 0.08505])
#: Foot sphere radius (m): the contact point lies this far below the foot centre.
FOOT_RADIUS = 0.02

#: Link masses (kg) and CoMs (m) in their own frames, FR, FL, RR, RL (models/a1.xml): hip bodies
#: (turned by the hip joint), thighs (after the thigh joint), calves (after the knee).
HIP_MASS, THIGH_MASS, CALF_MASS = 0.696, 1.013, 0.226
HIP_COMS = np.array([[-0.003311, -0.000635, 3.1e-05], [-0.003311, 0.000635, 3.1e-05],
                     [0.003311, -0.000635, 3.1e-05], [0.003311, 0.000635, 3.1e-05]])
THIGH_COMS = np.array([[-0.003237, -0.022327, -0.027326], [-0.003237, 0.022327, -0.027326],
                       [-0.003237, -0.022327, -0.027326], [-0.003237, 0.022327, -0.027326]])
CALF_COM = np.array([0.00472659, 0.0, -0.131975])

assert len(LEGS) == 4


def foot_positions(q: np.ndarray) -> np.ndarray:
    """Foot centres (4, 3) m in the trunk frame from joint angles q (12,) rad, leg by leg."""
    return leg_kinematics(q)[0]


def leg_kinematics(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(foot centres (4, 3) m in the trunk frame, Jacobians (4, 3, 3) d foot / d (hip, thigh, calf) in m/rad)."""
    q = np.asarray(q, float).reshape(4, 3)
    s0, c0 = np.sin(q[:, 0]), np.cos(q[:, 0])
    s1, c1 = np.sin(q[:, 1]), np.cos(q[:, 1])
    s12, c12 = np.sin(q[:, 1] + q[:, 2]), np.cos(q[:, 1] + q[:, 2])
    x = -THIGH_LENGTH * s1 - CALF_LENGTH * s12
    z = -THIGH_LENGTH * c1 - CALF_LENGTH * c12
    y = THIGH_OFFSETS
    pos = HIP_OFFSETS + np.stack([x, y * c0 - z * s0, y * s0 + z * c0], axis=1)
    # d(x, z) / d(thigh, calf) in the leg's sagittal plane, then turned by the hip.
    dx1, dx2 = z, -CALF_LENGTH * c12
    dz1, dz2 = -x, CALF_LENGTH * s12
    jac = np.empty((4, 3, 3))
    jac[:, 0, 0] = 0.0
    jac[:, 1, 0] = -y * s0 - z * c0
    jac[:, 2, 0] = y * c0 - z * s0
    jac[:, 0, 1], jac[:, 0, 2] = dx1, dx2
    jac[:, 1, 1], jac[:, 1, 2] = -dz1 * s0, -dz2 * s0
    jac[:, 2, 1], jac[:, 2, 2] = dz1 * c0, dz2 * c0
    return pos, jac


def nominal_foot_positions(height: float) -> np.ndarray:
    """Feet (4, 3) m in the trunk frame under the thigh joints, ``height`` m below the hips."""
    p = HIP_OFFSETS.copy()
    p[:, 1] += THIGH_OFFSETS
    p[:, 2] -= height
    return p


def _rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    r = np.zeros(a.shape + (3, 3))
    r[..., 0, 0] = 1.0
    r[..., 1, 1], r[..., 1, 2], r[..., 2, 1], r[..., 2, 2] = c, -s, s, c
    return r


def _rot_y(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    r = np.zeros(a.shape + (3, 3))
    r[..., 1, 1] = 1.0
    r[..., 0, 0], r[..., 0, 2], r[..., 2, 0], r[..., 2, 2] = c, s, -s, c
    return r


def gravity_torques(q: np.ndarray, gravity_b: np.ndarray) -> np.ndarray:
    """Joint torques (12,) N m that hold the legs' links (hip, thigh, calf bodies) still against
    gravity, given gravity's acceleration ``gravity_b`` (3,) m/s^2 in the trunk frame (R^T (0, 0, -g)).

    Each joint's torque is minus gravity's moment about its axis of the links beyond it:
    tau_j = -a_j . sum_links (c_link - o_j) x m_link g.
    """
    q = np.asarray(q, float).reshape(4, 3)
    g = np.asarray(gravity_b, float)
    rx = _rot_x(q[:, 0])
    r_thigh = rx @ _rot_y(q[:, 1])
    r_calf = rx @ _rot_y(q[:, 1] + q[:, 2])
    lateral = np.zeros((4, 3))
    lateral[:, 1] = THIGH_OFFSETS
    o_thigh = HIP_OFFSETS + np.einsum("lij,lj->li", rx, lateral)
    o_knee = o_thigh + r_thigh[:, :, 2] * -THIGH_LENGTH
    c_hip = HIP_OFFSETS + np.einsum("lij,lj->li", rx, HIP_COMS)
    c_thigh = o_thigh + np.einsum("lij,lj->li", r_thigh, THIGH_COMS)
    c_calf = o_knee + r_calf @ CALF_COM
    f_hip, f_thigh, f_calf = HIP_MASS * g, THIGH_MASS * g, CALF_MASS * g
    ax_hip = np.array([1.0, 0.0, 0.0])
    ax_pitch = rx[:, :, 1]  # the thigh and knee axes: the hip-turned y axis
    m_hip = (np.cross(c_hip - HIP_OFFSETS, f_hip) + np.cross(c_thigh - HIP_OFFSETS, f_thigh)
             + np.cross(c_calf - HIP_OFFSETS, f_calf))
    m_thigh = np.cross(c_thigh - o_thigh, f_thigh) + np.cross(c_calf - o_thigh, f_calf)
    m_knee = np.cross(c_calf - o_knee, f_calf)
    tau = np.stack([m_hip @ ax_hip, np.sum(m_thigh * ax_pitch, 1), np.sum(m_knee * ax_pitch, 1)], axis=1)
    return -tau.reshape(12)
