"""Single-rigid-body model and the ground-force QP of the convex MPC (di Carlo et al. 2018).

State (13,): x = [Theta (roll, pitch, yaw; rad), p (CoM, world; m), omega (world; rad/s),
v (CoM, world; m/s), g (9.81 m/s^2)], so that gravity enters linearly. Inputs: the ground
reaction force on the robot at each foot, u = [f_FR, f_FL, f_RR, f_RL] (12,) N, world frame.
Linearised about roll = pitch = 0 with the yaw of the reference (di Carlo's eqs. 16 to 18):

    Theta_dot = Rz(yaw)^T omega,  p_dot = v,
    omega_dot = I_w^-1 sum_i r_i x f_i,  I_w = Rz I_b Rz^T,  v_dot = sum_i f_i / m - g e_z,

with r_i the foot's contact point relative to the CoM. Discretised by forward Euler at the
prediction step dt and condensed over the horizon (X = A_qp x0 + B_qp U), the QP is

    min_U (X - X_ref)^T L (X - X_ref) + alpha |U|^2
    s.t. |f_x|, |f_y| <= mu f_z (pyramid), c_i f_min <= f_z <= c_i f_max (c_i = 1 in stance, else 0),

solved by OSQP. The constraint matrix does not change (a swing foot's bounds are zero, which
the cone extends to f_x and f_y), and the Hessian keeps its dense upper-triangle pattern, so
each solve updates the problem's numbers in place and warm-starts from the last solution.
"""

from __future__ import annotations

import numpy as np
import osqp
import scipy.sparse as sp

from multigait_msgs_py.robot import GRAVITY

NX = 13
NU = 12


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices (..., 3, 3) of vectors (..., 3): skew(a) @ b = a x b."""
    v = np.asarray(v, float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def state_matrix(yaw: float, dt: float) -> np.ndarray:
    """Discrete A (13, 13) about ``yaw`` (rad) for step ``dt`` (s)."""
    a = np.eye(NX)
    a[0:3, 6:9] = rot_z(yaw).T * dt
    a[3:6, 9:12] = np.eye(3) * dt
    a[11, 12] = -dt
    return a


def input_matrices(yaw: float, r: np.ndarray, mass: float, inertia_b: np.ndarray, dt: float) -> np.ndarray:
    """Discrete B (K, 13, 12) for the K contact-point sets r (K, 4, 3) m relative to the CoM,
    world frame; inertia_b (3, 3) kg m^2 in the trunk frame, turned by ``yaw``."""
    rz = rot_z(yaw)
    inv_iw = np.linalg.inv(rz @ inertia_b @ rz.T)
    r = np.asarray(r, float)
    b = np.zeros((r.shape[0], NX, NU))
    rot = inv_iw @ skew(r)  # (K, 4, 3, 3)
    for i in range(4):
        b[:, 6:9, 3 * i:3 * i + 3] = rot[:, i] * dt
        b[:, 9:12, 3 * i:3 * i + 3] = np.eye(3) / mass * dt
    return b


def condensed(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A_qp (N*13, 13), B_qp (N*13, N*12)) of x_{k+1} = A x_k + B_k u_k over N = len(b) steps."""
    n = b.shape[0]
    apow = np.empty((n + 1, NX, NX))
    apow[0] = np.eye(NX)
    for k in range(1, n + 1):
        apow[k] = a @ apow[k - 1]
    bqp = np.zeros((n, NX, n, NU))
    for j in range(n):
        bqp[j:, :, j, :] = apow[: n - j] @ b[j]
    return apow[1:].reshape(n * NX, NX), bqp.reshape(n * NX, n * NU)


def state_weights(theta, pos, omega, vel) -> np.ndarray:
    """The diagonal of L for one step (13,): the weights of MPCConfig, 0 on g."""
    return np.concatenate([theta, pos, omega, vel, [0.0]]).astype(float)


class ForceQP:
    """The horizon's ground-force QP on a fixed OSQP problem (module docstring)."""

    def __init__(self, horizon: int, mu: float, f_min: float, f_max: float, weight_force: float):
        self.n = horizon
        self.mu, self.f_min, self.f_max = mu, f_min, f_max
        self.alpha = weight_force
        nv = horizon * NU
        # Per foot: f_x -/+ mu f_z <= 0 (2 rows), f_y likewise, then f_z within its bounds.
        cone = np.array([[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu], [0, 0, 1]], float)
        self.a = sp.block_diag([cone] * (horizon * 4), format="csc")
        self.rows = 5 * 4 * horizon
        iu = np.triu_indices(nv)
        # CSC of the upper triangle: column by column, rows 0..j, so order the pairs by column.
        order = np.lexsort((iu[0], iu[1]))
        self._pr, self._pc = iu[0][order], iu[1][order]
        self.p_pattern = sp.csc_matrix((np.ones(len(self._pr)), (self._pr, self._pc)), shape=(nv, nv))
        assert np.array_equal(self.p_pattern.indices, self._pr)
        self.solver: osqp.OSQP | None = None
        self.last_status = ""
        self.last_iterations = 0

    def bounds(self, contact: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(l, u) (rows,) of the constraints for a contact table (N, 4) bool."""
        c = np.asarray(contact, float).reshape(-1)
        lo = np.full((c.size, 5), -np.inf)
        hi = np.zeros((c.size, 5))
        lo[:, 4], hi[:, 4] = c * self.f_min, c * self.f_max
        return lo.reshape(-1), hi.reshape(-1)

    def solve(self, x0: np.ndarray, x_ref: np.ndarray, a: np.ndarray, b: np.ndarray, weights: np.ndarray,
              contact: np.ndarray) -> np.ndarray | None:
        """Forces (N, 4, 3) N, world frame, or None when OSQP found no solution.

        x0 (13,); x_ref (N, 13) the states wanted after steps 1..N; a (13, 13) and b (N, 13, 12)
        from state_matrix / input_matrices; weights (13,) the diagonal of L per step;
        contact (N, 4) bool, the stance feet at each step.
        """
        aqp, bqp = condensed(a, b)
        n = self.n
        err = (aqp @ x0 - np.asarray(x_ref, float).reshape(-1)).reshape(n, NX)
        nv = n * NU
        h = np.zeros((nv, nv))
        q = np.zeros(nv)
        # Row block k of B_qp is zero past column block k: accumulate the products block by block.
        # Why not one (N*13, N*12) product: OpenBLAS threads a product that size, and on a loaded
        # machine the threads' hand-offs cost ten times the arithmetic (13 ms against 0.7 ms).
        for k in range(n):
            m = (k + 1) * NU
            rk = bqp[k * NX:(k + 1) * NX, :m]
            wr = rk * weights[:, None]
            h[:m, :m] += rk.T @ wr
            q[:m] += wr.T @ err[k]
        h *= 2.0
        q *= 2.0
        h[np.diag_indices_from(h)] += 2.0 * self.alpha
        # The cost's entries are of order (dt / m)^2: scaled to a unit diagonal, so that OSQP's
        # tolerances mean what they say (the minimiser is the same).
        scale = 1.0 / float(np.mean(np.diag(h)))
        h *= scale
        q *= scale
        lo, hi = self.bounds(contact)
        px = h[self._pr, self._pc]
        if self.solver is None:
            self.solver = osqp.OSQP()
            p = self.p_pattern.copy()
            p.data = px
            self.solver.setup(p, q, self.a, lo, hi, verbose=False, eps_abs=1e-4, eps_rel=1e-4,
                              max_iter=2000, polishing=False, warm_starting=True, adaptive_rho=True)
        else:
            self.solver.update(Px=px, q=q, l=lo, u=hi)
        res = self.solver.solve(raise_error=False)
        self.last_status = str(res.info.status)
        self.last_iterations = int(res.info.iter)
        if res.x is None or not np.all(np.isfinite(res.x)) or "solved" not in self.last_status.lower():
            return None
        return res.x.reshape(self.n, 4, 3)


def gravity_state() -> float:
    """The value of the state's last entry (m/s^2)."""
    return GRAVITY
