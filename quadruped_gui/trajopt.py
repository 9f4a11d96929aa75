"""Trajectory optimisation of an SRBD quadruped: the NLP of SPEC §3, solved by IPOPT.

Decision variables ``z = [x_0 … x_{K−1}, u_0 … u_{K−2}]`` (37K − 12): states (25,) per
knot and forces (12,) per interval (see ``srbd`` for their layout).

Constraint groups (each a small class below; ``QuadrupedNLP`` wires them together):

* ``Dynamics``: explicit Euler for p, v, ω, ``x_{k+1} − x_k − f(x_k, u_k)·dt = 0``, and
  the quaternion stepped on the unit sphere, ``q_{k+1} − q_k ⊗ exp(½ ω_k dt) = 0``;
* ``FinalOrientation``: vector part of ``q_goal⁻¹ ⊗ q_{K−1}`` = 0 (three equations;
  |q| is kept by the step and q_0 is fixed, so four would be rank-deficient);
* ``NoSlip``: ``p̄_i,k+1 − p̄_i,k = 0`` (x, y) for a leg in contact at k and k+1;
* ``Friction``: ``±f_x − μ f_z ≤ 0``, ``±f_y − μ f_z ≤ 0`` for a leg in contact at k;
* ``Kinematics``: ``lb_i ≤ R_kᵀ (p_i,k − p_k) ≤ ub_i`` for every knot and leg;
* ``UnitQuaternion`` (optional, redundant with the exponential step): ``q_kᵀ q_k = 1``.

Variable bounds fix the initial state, the final position, velocity and feet, put feet
in contact on the ground, keep swing feet above it, make contact forces push and swing
forces zero, and bound every force component by ``force_limit_factor · m g``.

The Jacobian and the Hessian of the Lagrangian are analytic with a sparsity structure
declared once; values are computed for all knots in one numpy call per block.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import srbd
from .errors import InputError
from .scenario import HESSIANS, Scenario
from .solver_settings import validate_settings
from .srbd import NB, NU, NX, N_LEGS, P0, Q0, V0, W0, FEET0, Model

log = logging.getLogger(__name__)

INF = 1e20

# --------------------------------------------------------------------------------------
# The exponential quaternion step and its derivatives.

_SERIES_BELOW = 0.1


def _sinc_terms(theta: np.ndarray):
    """``s = sinθ/θ``, ``a = s'/θ``, ``b = a'/θ`` (each (N,)), by series near θ = 0."""
    th = np.asarray(theta, dtype=float)
    t2 = th * th
    small = th < _SERIES_BELOW
    safe = np.where(small, 1.0, th)
    sn, cs = np.sin(safe), np.cos(safe)
    s = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0 - t2 ** 3 / 5040.0, sn / safe)
    a = np.where(small, -1.0 / 3.0 + t2 / 30.0 - t2 * t2 / 840.0,
                 (safe * cs - sn) / safe ** 3)
    b = np.where(small, 1.0 / 15.0 - t2 / 210.0 + t2 * t2 / 7560.0,
                 (3.0 * sn - 3.0 * safe * cs - safe * safe * sn) / safe ** 5)
    return s, a, b


def exp_step(w: np.ndarray, dt: float):
    """``e = exp(½ ω dt)`` (N, 4) and its Jacobian ``∂e/∂ω`` (N, 4, 3), ω (N, 3) rad/s."""
    c = 0.5 * dt
    phi = c * np.asarray(w, dtype=float)
    theta = np.linalg.norm(phi, axis=-1)
    s, a, _ = _sinc_terms(theta)
    e = np.empty(phi.shape[:-1] + (4,))
    e[..., 0] = np.cos(theta)
    e[..., 1:] = s[..., None] * phi
    jac = np.empty(phi.shape[:-1] + (4, 3))
    jac[..., 0, :] = -c * s[..., None] * phi
    jac[..., 1:, :] = c * (s[..., None, None] * np.eye(3) + a[..., None, None] * phi[..., :, None] * phi[..., None, :])
    return e, jac


def exp_step_hessian(w: np.ndarray, dt: float, weights: np.ndarray) -> np.ndarray:
    """``Σ_j weights_j ∂²e_j/∂ω²`` (N, 3, 3) for ``e = exp(½ ω dt)``; weights (N, 4)."""
    c = 0.5 * dt
    phi = c * np.asarray(w, dtype=float)
    theta = np.linalg.norm(phi, axis=-1)
    s, a, b = _sinc_terms(theta)
    w0 = weights[..., 0]
    wv = weights[..., 1:]
    wphi = np.einsum("...i,...i->...", wv, phi)
    pp = phi[..., :, None] * phi[..., None, :]
    eye = np.eye(3)
    h = (w0[..., None, None] * (-s[..., None, None] * eye - a[..., None, None] * pp)
         + a[..., None, None] * (wv[..., :, None] * phi[..., None, :] + phi[..., :, None] * wv[..., None, :]
                                 + wphi[..., None, None] * eye)
         + (b * wphi)[..., None, None] * pp)
    return c * c * h


_QUAT_BASIS_LEFT = srbd.quat_left(np.eye(4))  # (4, 4, 4): L(e_a), with L(q) = Σ_a q_a L(e_a)


# --------------------------------------------------------------------------------------
# Sparse blocks.


def _pattern(m: int, n: int, kind: str):
    if kind == "dense":
        i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    elif kind == "diag":
        i = j = np.arange(min(m, n))
    elif kind == "lower":
        i, j = np.tril_indices(m)
    else:  # pragma: no cover - programming error
        raise ValueError(kind)
    return np.ravel(i), np.ravel(j)


@dataclass
class Block:
    """A block repeated N times: ``rows0`` (N,) + pattern rows, ``cols0`` (N,) + pattern
    columns.  ``take(values)`` picks the pattern's entries from (N, m, n) values."""

    rows0: np.ndarray
    cols0: np.ndarray
    m: int
    n: int
    kind: str = "dense"

    def __post_init__(self):
        self.pi, self.pj = _pattern(self.m, self.n, self.kind)

    def rows(self) -> np.ndarray:
        return (np.asarray(self.rows0)[:, None] + self.pi[None, :]).ravel()

    def cols(self) -> np.ndarray:
        return (np.asarray(self.cols0)[:, None] + self.pj[None, :]).ravel()

    def take(self, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if values.ndim == 0:
            return np.full(len(self.rows0) * len(self.pi), float(values))
        values = np.broadcast_to(values, (len(self.rows0), self.m, self.n))
        return values[:, self.pi, self.pj].ravel()


class Assembler:
    """Fixed triplet structure from blocks, with duplicates summed.

    ``structure`` is declared once from the blocks (never from computed values), and
    ``values(parts)`` maps the blocks' raw values, in block order, onto it.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, ncols: int, lower: bool = False):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        if lower:
            rows, cols = np.maximum(rows, cols), np.minimum(rows, cols)
        keys = rows * ncols + cols
        uniq, inverse = np.unique(keys, return_inverse=True)
        self.n_raw = len(keys)
        self.nnz = len(uniq)
        self.rows = (uniq // ncols).astype(np.int32)
        self.cols = (uniq % ncols).astype(np.int32)
        self.inverse = inverse.ravel()

    def values(self, raw: np.ndarray) -> np.ndarray:
        return np.bincount(self.inverse, weights=raw, minlength=self.nnz)


# --------------------------------------------------------------------------------------
# Variable layout.


class Layout:
    """Index arithmetic of ``z``: state ``x_k`` at ``25k``, force ``u_k`` at ``25K + 12k``."""

    def __init__(self, n_knots: int):
        self.K = n_knots
        self.n_x = NX * n_knots
        self.n = self.n_x + NU * (n_knots - 1)

    def x(self, k, offset: int = 0) -> np.ndarray:
        return NX * np.asarray(k) + offset

    def u(self, k, offset: int = 0) -> np.ndarray:
        return self.n_x + NU * np.asarray(k) + offset

    def split(self, z: np.ndarray):
        return z[:self.n_x].reshape(self.K, NX), z[self.n_x:].reshape(self.K - 1, NU)


# --------------------------------------------------------------------------------------
# Constraint groups.


class Group:
    """One constraint group: rows, bounds, values, Jacobian and Hessian blocks.

    Jacobian blocks have rows local to the group; Hessian blocks use variable indices.
    """

    name = "group"
    n = 0

    def bounds(self):
        return np.zeros(self.n), np.zeros(self.n)

    def values(self, xs, us) -> np.ndarray:
        raise NotImplementedError

    def jac_blocks(self) -> list[Block]:
        raise NotImplementedError

    def jac_values(self, xs, us) -> list[np.ndarray]:
        raise NotImplementedError

    def hess_blocks(self) -> list[Block]:
        return []

    def hess_values(self, xs, us, lam) -> list[np.ndarray]:
        return []


class Dynamics(Group):
    """Rows per interval k (13): ``[p, v, q, ω]``::

        p_{k+1} − p_k − v_k dt = 0
        v_{k+1} − v_k − (g + Σ f_i / m) dt = 0
        q_{k+1} − q_k ⊗ exp(½ ω_k dt) = 0
        ω_{k+1} − ω_k − I⁻¹ (R_kᵀ τ_k − ω_k × I ω_k) dt = 0
    """

    name = "dynamics"

    def __init__(self, lay: Layout, model: Model, dt: float):
        self.lay, self.model, self.dt = lay, model, dt
        self.N = lay.K - 1
        self.n = NB * self.N
        k = np.arange(self.N)
        r = NB * k
        x0, x1, u0 = lay.x(k), lay.x(k + 1), lay.u(k)
        B = Block
        self._jac = [
            # p rows
            B(r + 0, x1 + P0, 3, 3, "diag"), B(r + 0, x0 + P0, 3, 3, "diag"), B(r + 0, x0 + V0, 3, 3, "diag"),
            # v rows
            B(r + 3, x1 + V0, 3, 3, "diag"), B(r + 3, x0 + V0, 3, 3, "diag"),
            *[B(r + 3, u0 + 3 * i, 3, 3, "diag") for i in range(N_LEGS)],
            # q rows
            B(r + 6, x1 + Q0, 4, 4, "diag"), B(r + 6, x0 + Q0, 4, 4), B(r + 6, x0 + W0, 4, 3),
            # ω rows
            B(r + 10, x1 + W0, 3, 3, "diag"), B(r + 10, x0 + W0, 3, 3), B(r + 10, x0 + Q0, 3, 4),
            B(r + 10, x0 + P0, 3, 3),
            *[B(r + 10, x0 + FEET0 + 3 * i, 3, 3) for i in range(N_LEGS)],
            *[B(r + 10, u0 + 3 * i, 3, 3) for i in range(N_LEGS)],
        ]
        self._hess = [
            B(x0 + Q0, x0 + Q0, 4, 4, "lower"),        # ω rows: qq
            B(x0 + Q0, x0 + P0, 4, 3),                 # q–p
            *[B(x0 + Q0, x0 + FEET0 + 3 * i, 4, 3) for i in range(N_LEGS)],  # q–p_i
            *[B(x0 + Q0, u0 + 3 * i, 4, 3) for i in range(N_LEGS)],          # q–f_i
            *[B(x0 + FEET0 + 3 * i, u0 + 3 * i, 3, 3) for i in range(N_LEGS)],  # p_i–f_i
            *[B(x0 + P0, u0 + 3 * i, 3, 3) for i in range(N_LEGS)],          # p–f_i
            B(x0 + W0, x0 + W0, 3, 3, "lower"),        # ω rows ωω and q rows ωω
            B(x0 + Q0, x0 + W0, 4, 3),                 # q rows: q–ω
        ]

    def values(self, xs, us):
        dt, m = self.dt, self.model
        x0, x1 = xs[:-1], xs[1:]
        c = np.empty((self.N, NB))
        c[:, 0:3] = x1[:, 0:3] - x0[:, 0:3] - dt * x0[:, 3:6]
        acc = us.reshape(self.N, N_LEGS, 3).sum(axis=1) / m.mass
        acc[:, 2] -= m.gravity
        c[:, 3:6] = x1[:, 3:6] - x0[:, 3:6] - dt * acc
        e, _ = exp_step(x0[:, 10:13], dt)
        c[:, 6:10] = x1[:, 6:10] - srbd.quat_mul(x0[:, 6:10], e)
        wdot = srbd.dynamics(m, x0, us)[:, 10:13]
        c[:, 10:13] = x1[:, 10:13] - x0[:, 10:13] - dt * wdot
        return c.ravel()

    def jac_values(self, xs, us):
        dt = self.dt
        x0 = xs[:-1]
        a, b = srbd.jacobians(self.model, x0, us)
        e, je = exp_step(x0[:, 10:13], dt)
        one, eye3 = 1.0, np.eye(3)
        parts = [one, -one, -dt,
                 one, -one, *([-dt / self.model.mass] * N_LEGS),
                 one, -srbd.quat_right(e), -srbd.quat_left(x0[:, 6:10]) @ je,
                 one, -eye3 - dt * a[:, 10:13, 10:13], -dt * a[:, 10:13, 6:10], -dt * a[:, 10:13, 0:3],
                 *[-dt * a[:, 10:13, FEET0 + 3 * i:FEET0 + 3 * i + 3] for i in range(N_LEGS)],
                 *[-dt * b[:, 10:13, 3 * i:3 * i + 3] for i in range(N_LEGS)]]
        return [blk.take(v) for blk, v in zip(self._jac, parts)]

    def jac_blocks(self):
        return self._jac

    def hess_blocks(self):
        return self._hess

    def hess_values(self, xs, us, lam):
        dt, model = self.dt, self.model
        x0 = xs[:-1]
        lam = lam.reshape(self.N, NB)
        q, w = x0[:, 6:10], x0[:, 10:13]
        p = x0[:, 0:3]
        feet = x0[:, FEET0:].reshape(self.N, N_LEGS, 3)
        f = us.reshape(self.N, N_LEGS, 3)
        inertia = model.inertia_matrix
        # ω rows: λᵀ(−dt I⁻¹(Rᵀτ − ω×Iω)) = μᵀ(Rᵀτ − ω×Iω), μ = −dt I⁻¹ λ_ω
        mu = -dt * lam[:, 10:13] @ model.inertia_inv.T
        tau = srbd.torque(x0, us)
        h_qq = 2.0 * np.einsum("ijab,ki,kj->kab", srbd.ROT_C, tau, mu)
        g_qt = 2.0 * np.einsum("ijab,kj,kb->kai", srbd.ROT_C, mu, q)  # ∂²/∂q∂τ (N, 4, 3)
        fh = srbd.hat(f)
        rh = srbd.hat(feet - p[:, None, :])
        nu = np.einsum("kij,kj->ki", srbd.quat_to_rot(q), mu)  # R μ
        nuh = srbd.hat(nu)
        muh = srbd.hat(mu)
        h_ww = muh @ inertia - inertia @ muh
        # q rows: −λ_qᵀ (q ⊗ e(ω))
        lq = lam[:, 6:10]
        e, je = exp_step(w, dt)
        wts = np.einsum("kji,kj->ki", srbd.quat_left(q), lq)  # L(q)ᵀ λ_q
        h_ww = h_ww - exp_step_hessian(w, dt, wts)
        h_qw = -np.einsum("aji,kj,kil->kal", _QUAT_BASIS_LEFT, lq, je)
        parts = [h_qq, g_qt @ fh.sum(axis=1),
                 *[-g_qt @ fh[:, i] for i in range(N_LEGS)],
                 *[g_qt @ rh[:, i] for i in range(N_LEGS)],
                 *[-nuh] * N_LEGS,
                 *[nuh] * N_LEGS,
                 h_ww, h_qw]
        return [blk.take(v) for blk, v in zip(self._hess, parts)]


class FinalOrientation(Group):
    """``vec(q_goal⁻¹ ⊗ q_{K−1}) = 0``: three linear equations pinning the final orientation."""

    name = "final_orientation"
    n = 3

    def __init__(self, lay: Layout, q_goal: np.ndarray):
        self.M = srbd.quat_left(srbd.quat_conj(q_goal))[1:, :]  # (3, 4)
        self.col = lay.x(lay.K - 1, Q0)
        self._jac = [Block(np.array([0]), np.array([self.col]), 3, 4)]

    def values(self, xs, us):
        return self.M @ xs[-1, 6:10]

    def jac_blocks(self):
        return self._jac

    def jac_values(self, xs, us):
        return [self._jac[0].take(self.M[None])]


class NoSlip(Group):
    """``p̄_i,k+1 − p̄_i,k = 0`` (x, y) for every leg i in contact at knots k and k+1."""

    name = "no_slip"

    def __init__(self, lay: Layout, contact: np.ndarray):
        k, i = np.nonzero(contact[:-1] & contact[1:])
        self.k, self.i = k, i
        self.n = 2 * len(k)
        r = 2 * np.arange(len(k))
        self._jac = [Block(r, lay.x(k + 1, FEET0) + 3 * i, 2, 2, "diag"),
                     Block(r, lay.x(k, FEET0) + 3 * i, 2, 2, "diag")]

    def values(self, xs, us):
        feet = xs[:, FEET0:].reshape(-1, N_LEGS, 3)
        return (feet[self.k + 1, self.i, :2] - feet[self.k, self.i, :2]).ravel()

    def jac_blocks(self):
        return self._jac

    def jac_values(self, xs, us):
        return [self._jac[0].take(1.0), self._jac[1].take(-1.0)]


class Friction(Group):
    """Linearised pyramid, for every leg i in contact during interval k::

        f_x − μ f_z ≤ 0,  −f_x − μ f_z ≤ 0,  f_y − μ f_z ≤ 0,  −f_y − μ f_z ≤ 0
    """

    name = "friction"

    def __init__(self, lay: Layout, contact: np.ndarray, mu: float):
        k, i = np.nonzero(contact[:-1])
        self.k, self.i = k, i
        self.n = 4 * len(k)
        self.M = np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu]])
        self._jac = [Block(4 * np.arange(len(k)), lay.u(k, 3 * i), 4, 3)]

    def bounds(self):
        return np.full(self.n, -INF), np.zeros(self.n)

    def values(self, xs, us):
        f = us.reshape(-1, N_LEGS, 3)[self.k, self.i]
        return (f @ self.M.T).ravel()

    def jac_blocks(self):
        return self._jac

    def jac_values(self, xs, us):
        return [self._jac[0].take(self.M[None])]


class Kinematics(Group):
    """Foot boxes in the body frame, every knot k and leg i: ``lb_i ≤ R_kᵀ(p_i,k − p_k) ≤ ub_i``."""

    name = "kinematics"

    def __init__(self, lay: Layout, model: Model):
        K = lay.K
        self.K = K
        self.n = 3 * N_LEGS * K
        self.lb = np.tile(model.foot_lower.ravel(), K)
        self.ub = np.tile(model.foot_upper.ravel(), K)
        k = np.arange(K)
        r = 3 * N_LEGS * k
        x = lay.x(k)
        B = Block
        self._jac = []
        self._hess = []
        for i in range(N_LEGS):
            self._jac += [B(r + 3 * i, x + Q0, 3, 4), B(r + 3 * i, x + P0, 3, 3),
                          B(r + 3 * i, x + FEET0 + 3 * i, 3, 3)]
            self._hess += [B(x + Q0, x + Q0, 4, 4, "lower"), B(x + Q0, x + FEET0 + 3 * i, 4, 3),
                           B(x + Q0, x + P0, 4, 3)]

    def bounds(self):
        return self.lb, self.ub

    def _rel(self, xs):
        return xs[:, FEET0:].reshape(self.K, N_LEGS, 3) - xs[:, None, 0:3]

    def values(self, xs, us):
        rel = self._rel(xs)
        rot = srbd.quat_to_rot(xs[:, 6:10])
        return np.einsum("kji,klj->kli", rot, rel).ravel()

    def jac_blocks(self):
        return self._jac

    def jac_values(self, xs, us):
        rel = self._rel(xs)
        q = xs[:, 6:10]
        rt = np.swapaxes(srbd.quat_to_rot(q), -1, -2)
        out = []
        for i, (bq, bp, bf) in enumerate(zip(*[iter(self._jac)] * 3)):
            out += [bq.take(srbd.rot_t_apply_dq(q, rel[:, i])), bp.take(-rt), bf.take(rt)]
        return out

    def hess_blocks(self):
        return self._hess

    def hess_values(self, xs, us, lam):
        rel = self._rel(xs)
        q = xs[:, 6:10]
        lam = lam.reshape(self.K, N_LEGS, 3)
        out = []
        for i in range(N_LEGS):
            bqq, bqf, bqp = self._hess[3 * i:3 * i + 3]
            h_qq = 2.0 * np.einsum("ijab,ki,kj->kab", srbd.ROT_C, rel[:, i], lam[:, i])
            g = 2.0 * np.einsum("ijab,kj,kb->kai", srbd.ROT_C, lam[:, i], q)
            out += [bqq.take(h_qq), bqf.take(g), bqp.take(-g)]
        return out


class UnitQuaternion(Group):
    """``q_kᵀ q_k − 1 = 0`` for k = 1 … K−1 (the seed's; redundant with the exp step)."""

    name = "unit_quaternion"

    def __init__(self, lay: Layout):
        self.k = np.arange(1, lay.K)
        self.n = len(self.k)
        self._jac = [Block(np.arange(self.n), lay.x(self.k, Q0), 1, 4)]
        self._hess = [Block(lay.x(self.k, Q0), lay.x(self.k, Q0), 4, 4, "diag")]

    def values(self, xs, us):
        q = xs[self.k, 6:10]
        return np.einsum("ki,ki->k", q, q) - 1.0

    def jac_blocks(self):
        return self._jac

    def jac_values(self, xs, us):
        return [self._jac[0].take(2.0 * xs[self.k, None, 6:10])]

    def hess_blocks(self):
        return self._hess

    def hess_values(self, xs, us, lam):
        return [self._hess[0].take(2.0 * lam[:, None, None] * np.eye(4))]


# --------------------------------------------------------------------------------------
# Objective.


class Regulariser:
    """Quadratic regulariser of smoothness and effort, forces scaled by m g::

        J = w_f dt Σ_k |f_k/mg|² + w_df Σ_k |(f_{k+1} − f_k)/mg|²
            + w_ω dt Σ_k |ω_k|² + w_dω Σ_k |ω_{k+1} − ω_k|²
            + w_q dt Σ_k |q_k − q̄_k|²        (q̄: the slerp from start to goal)

    With all weights zero this is the seed's pure feasibility problem.  The Hessian is
    constant (diagonal plus the couplings of consecutive knots).
    """

    def __init__(self, lay: Layout, model: Model, dt: float, w_force: float, w_rate: float,
                 w_omega: float, w_omega_rate: float, w_posture: float = 0.0, q_ref: np.ndarray | None = None):
        K = lay.K
        sf = 1.0 / model.weight ** 2
        ui = lay.u(0) + np.arange(NU * (K - 1))
        wi = (lay.x(np.arange(K))[:, None] + W0 + np.arange(3)).ravel()
        qi = lay.x(np.arange(K))[:, None] + Q0 + np.arange(4)
        # (indices (N, d) per knot, reference (N, d) or 0, weight of Σ|v − ref|², weight of Σ|v_{k+1} − v_k|²)
        self.terms = [(ui.reshape(K - 1, NU), 0.0, w_force * dt * sf, w_rate * sf),
                      (wi.reshape(K, 3), 0.0, w_omega * dt, w_omega_rate),
                      (qi, 0.0 if q_ref is None else q_ref, w_posture * dt, 0.0)]
        self.active = any(c > 0 for _, _, a, b in self.terms for c in (a, b))
        rows, cols, vals = [], [], []
        for idx, _, ca, cb in self.terms:
            rows.append(idx.ravel())
            cols.append(idx.ravel())
            vals.append(np.full(idx.size, 2.0 * ca))
            if len(idx) > 1:
                a, b = idx[:-1].ravel(), idx[1:].ravel()
                rows += [a, b, b]
                cols += [a, b, a]
                vals += [np.full(a.size, 2.0 * cb), np.full(a.size, 2.0 * cb), np.full(a.size, -2.0 * cb)]
        self.h_rows = np.concatenate(rows)
        self.h_cols = np.concatenate(cols)
        self.h_vals = np.concatenate(vals)

    def value(self, z) -> float:
        if not self.active:
            return 0.0
        total = 0.0
        for idx, ref, ca, cb in self.terms:
            v = z[idx]
            d = np.diff(v, axis=0)
            e = v - ref
            total += ca * np.sum(e * e) + cb * np.sum(d * d)
        return float(total)

    def gradient(self, z) -> np.ndarray:
        g = np.zeros_like(z)
        for idx, ref, ca, cb in self.terms:
            v = z[idx]
            gv = 2.0 * ca * (v - ref)
            if len(v) > 1:
                d = np.diff(v, axis=0)
                gv[1:] += 2.0 * cb * d
                gv[:-1] -= 2.0 * cb * d
            g[idx] += gv
        return g


# --------------------------------------------------------------------------------------
# Options, results.


@dataclass(frozen=True)
class SolveOptions:
    """Solver settings.  ``objective``: "regularised" (default) or "zero" (the seed's).

    The regulariser's weights (see ``Regulariser``) were chosen by the benchmark
    (BENCHMARKS.md): they keep each step of the plan close to an accurate integration
    of its own forces and the body near the start→goal slerp, at little cost in
    iterations.
    """

    hessian: str = "exact"  # or "limited-memory"
    max_iter: int = 500
    objective: str = "regularised"
    w_force: float = 0.1
    w_rate: float = 0.1
    w_omega: float = 0.1
    w_omega_rate: float = 0.1
    w_posture: float = 10.0
    unit_quaternion_constraint: bool = False
    tol: float = 1e-6
    constr_viol_tol: float = 1e-8
    mu_strategy: str = "adaptive"
    print_level: int = 0
    extra_ipopt: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.hessian not in HESSIANS:
            raise InputError(f"hessian: expected 'exact' or 'limited-memory', got {self.hessian!r}")
        if self.objective not in ("regularised", "zero"):
            raise InputError(f"objective: expected 'regularised' or 'zero', got {self.objective!r}")
        if not isinstance(self.max_iter, int) or self.max_iter < 0:
            raise InputError(f"max iterations: expected a whole number ≥ 0, got {self.max_iter!r}")


def solve_options(settings: dict | None = None, **extra) -> SolveOptions:
    """The options of the user's solver settings (a scenario file's ``solver`` object,
    the command line's flags, the window's solve panel: keys of
    ``solver_settings.SOLVER_SETTINGS``), checked by that table's rules, plus ``extra``
    keywords of ``SolveOptions`` (``objective``…)."""
    checked = validate_settings(settings or {}, "solver")
    return SolveOptions(**{**checked, **extra})


STATUS_OF_IPOPT = {0: "optimal", 1: "acceptable", -1: "max_iter", 2: "infeasible",
                   5: "cancelled", -4: "max_iter", -5: "max_iter"}


@dataclass
class SolveResult:
    """Outcome of a solve.  Arrays: ``t`` (K,) s, ``x`` (K, 25), ``u`` (K−1, 12) N,
    ``contact`` (K, 4) bool; ``violations`` maps each constraint group (and "bounds")
    to its largest unscaled violation."""

    status: str
    ipopt_status: int
    ipopt_message: str
    message: str
    iterations: int
    solve_seconds: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    contact: np.ndarray
    violations: dict
    objective: float = 0.0
    n_variables: int = 0
    n_constraints: int = 0
    jac_nnz: int = 0
    hess_nnz: int = 0

    @property
    def converged(self) -> bool:
        return self.status in ("optimal", "acceptable")

    @property
    def max_violation(self) -> float:
        return max(self.violations.values()) if self.violations else 0.0


# --------------------------------------------------------------------------------------
# The NLP.


def check_gait(scenario: Scenario) -> None:
    """Refuse, before any solve, gaits that can have no solution (``InputError``)."""
    cells = scenario.grid.cells
    if not cells.any():
        raise InputError("gait: no foot is ever in contact; paint contacts on the grid or apply a move type")
    if not cells[:, -1].any():
        raise InputError("gait: every foot is in the air in the last gait slot; the robot cannot come to "
                         "rest at the goal out of a flight, so put at least one foot down there")


class QuadrupedNLP:
    """The trajectory optimisation problem of a scenario, as a cyipopt problem object."""

    def __init__(self, scenario: Scenario, options: SolveOptions = SolveOptions()):
        check_gait(scenario)
        self.scenario = scenario
        self.options = options
        self.model = model = scenario.model
        timing = scenario.timing
        self.dt = dt = timing.dt
        self.K = K = timing.n_knots
        self.lay = lay = Layout(K)
        self.n = lay.n
        self.contact = scenario.grid.knot_contacts()
        self.q_start = scenario.initial.quat
        q_goal = scenario.final.quat
        if q_goal @ self.q_start < 0.0:
            q_goal = -q_goal
        self.q_goal = q_goal
        self.groups: list[Group] = [Dynamics(lay, model, dt), FinalOrientation(lay, q_goal),
                                    NoSlip(lay, self.contact), Friction(lay, self.contact, model.friction),
                                    Kinematics(lay, model)]
        if options.unit_quaternion_constraint:
            self.groups.append(UnitQuaternion(lay))
        self.offsets = np.cumsum([0] + [g.n for g in self.groups])
        self.m = int(self.offsets[-1])
        cl, cu = zip(*(g.bounds() for g in self.groups))
        self.cl, self.cu = np.concatenate(cl), np.concatenate(cu)
        w = (0.0,) * 5 if options.objective == "zero" else (
            options.w_force, options.w_rate, options.w_omega, options.w_omega_rate, options.w_posture)
        self.q_ref = srbd.slerp(self.q_start, self.q_goal, np.linspace(0.0, 1.0, K))
        self.reg = Regulariser(lay, model, dt, *w, q_ref=self.q_ref)
        # Declared structures.
        jr, jc = [], []
        for off, g in zip(self.offsets, self.groups):
            for b in g.jac_blocks():
                jr.append(b.rows() + off)
                jc.append(b.cols())
        self.jac = Assembler(np.concatenate(jr), np.concatenate(jc), self.n)
        hr, hc = [self.reg.h_rows], [self.reg.h_cols]
        for g in self.groups:
            for b in g.hess_blocks():
                hr.append(b.rows())
                hc.append(b.cols())
        self.hess = Assembler(np.concatenate(hr), np.concatenate(hc), self.n, lower=True)
        self.lb, self.ub = self._variable_bounds()
        self.iterations = 0
        self.progress: Callable | None = None
        self.should_stop: Callable | None = None

    # Bounds and the initial guess ---------------------------------------------------
    def _variable_bounds(self):
        K, model = self.K, self.model
        sc = self.scenario
        xl = np.full((K, NX), -INF)
        xu = np.full((K, NX), INF)
        feet_l = xl[:, FEET0:].reshape(K, N_LEGS, 3)
        feet_u = xu[:, FEET0:].reshape(K, N_LEGS, 3)
        feet_l[:, :, 2] = 0.0
        feet_u[:, :, 2] = np.where(self.contact, 0.0, INF)
        start = np.concatenate([sc.initial.position, np.zeros(3), self.q_start, np.zeros(3),
                                model.stance(sc.initial.position, self.q_start).ravel()])
        xl[0] = xu[0] = start
        for sl, val in ((slice(0, 3), sc.final.position), (slice(3, 6), np.zeros(3)),
                        (slice(FEET0, NX), model.stance(sc.final.position, self.q_goal).ravel())):
            xl[-1, sl] = xu[-1, sl] = val
        lim = model.force_limit
        c = self.contact[:-1, :, None]
        ul = np.where(c, np.array([-lim, -lim, 0.0]), 0.0).reshape(K - 1, NU)
        uu = np.where(c, np.full(3, lim), 0.0).reshape(K - 1, NU)
        return np.concatenate([xl.ravel(), ul.ravel()]), np.concatenate([xu.ravel(), uu.ravel()])

    def initial_guess(self) -> np.ndarray:
        """Base interpolated (position linearly, orientation by slerp), feet at the
        nominal stance of the interpolated pose (held still through each contact
        phase), the weight shared over the legs in contact."""
        K, model, sc = self.K, self.model, self.scenario
        s = np.linspace(0.0, 1.0, K)
        p0, p1 = np.array(sc.initial.position), np.array(sc.final.position)
        xs = np.zeros((K, NX))
        xs[:, 0:3] = p0 + s[:, None] * (p1 - p0)
        tf = (K - 1) * self.dt
        xs[1:-1, 3:6] = (p1 - p0) / tf
        q = srbd.slerp(self.q_start, self.q_goal, s)
        xs[:, 6:10] = q
        phi = srbd.quat_log(srbd.quat_mul(srbd.quat_conj(self.q_start), self.q_goal))
        xs[:-1, 10:13] = 2.0 * phi / tf
        feet = xs[:, 0:3, None].transpose(0, 2, 1) + np.einsum("kij,lj->kli", srbd.quat_to_rot(q), model.nominal_feet)
        feet[:, :, 2] = 0.0
        for i in range(N_LEGS):  # hold a foot still through each contact run
            c = self.contact[:, i]
            k = 0
            while k < K:
                if c[k]:
                    e = k
                    while e + 1 < K and c[e + 1]:
                        e += 1
                    anchor = 0 if k == 0 else (K - 1 if e == K - 1 else (k + e) // 2)
                    feet[k:e + 1, i] = feet[anchor, i]
                    k = e + 1
                else:
                    k += 1
        xs[:, FEET0:] = feet.reshape(K, 12)
        us = np.zeros((K - 1, N_LEGS, 3))
        nc = self.contact[:-1].sum(axis=1)
        us[:, :, 2] = np.where(self.contact[:-1], model.weight / np.maximum(nc, 1)[:, None], 0.0)
        z = np.concatenate([xs.ravel(), us.ravel()])
        return np.clip(z, self.lb, self.ub)

    # cyipopt callbacks ---------------------------------------------------------------
    def objective(self, z):
        return self.reg.value(z)

    def gradient(self, z):
        return self.reg.gradient(z)

    def constraints(self, z):
        xs, us = self.lay.split(z)
        return np.concatenate([g.values(xs, us) for g in self.groups])

    def jacobianstructure(self):
        return self.jac.rows, self.jac.cols

    def jacobian(self, z):
        xs, us = self.lay.split(z)
        raw = np.concatenate([v for g in self.groups for v in g.jac_values(xs, us)])
        return self.jac.values(raw)

    def hessianstructure(self):
        return self.hess.rows, self.hess.cols

    def hessian(self, z, lagrange, obj_factor):
        xs, us = self.lay.split(z)
        parts = [obj_factor * self.reg.h_vals]
        for off, g in zip(self.offsets, self.groups):
            if g.hess_blocks():
                parts.extend(g.hess_values(xs, us, lagrange[off:off + g.n]))
        return self.hess.values(np.concatenate(parts))

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                     regularization_size, alpha_du, alpha_pr, ls_trials):
        self.iterations = int(iter_count)
        if self.progress is not None:
            self.progress(int(iter_count), float(inf_pr), float(inf_du))
        if self.should_stop is not None and self.should_stop():
            return False
        return True

    # Evaluation -----------------------------------------------------------------------
    def violations(self, z) -> dict:
        """Largest unscaled violation of each constraint group and of the variable bounds."""
        xs, us = self.lay.split(z)
        out = {}
        for off, g in zip(self.offsets, self.groups):
            c = g.values(xs, us)
            lo, hi = self.cl[off:off + g.n], self.cu[off:off + g.n]
            out[g.name] = float(np.max(np.maximum(lo - c, c - hi), initial=0.0))
        out["bounds"] = float(np.max(np.maximum(self.lb - z, z - self.ub), initial=0.0))
        return out


def summary_message(status: str, iterations: int, seconds: float | None, violations: dict,
                    ipopt_msg: str = "") -> str:
    """The plain-words sentence on how a solve ended (shown by the CLI and the GUI)."""
    violations = {k: float(v) for k, v in (violations or {}).items() if isinstance(v, (int, float))}
    took = f" ({seconds:.2f} s)" if isinstance(seconds, (int, float)) else ""
    worst = max(violations, key=violations.get) if violations else None
    worst_txt = f"{worst.replace('_', ' ')} {violations[worst]:.2g}" if worst else "none"
    if status == "optimal":
        return f"Converged: a feasible motion in {iterations} iterations{took}."
    if status == "acceptable":
        return (f"Converged to IPOPT's acceptable level in {iterations} iterations{took}; "
                f"largest violation {worst_txt}.")
    if status == "max_iter":
        return f"Not converged after {iterations} iterations; largest violation: {worst_txt}."
    if status == "infeasible":
        return (f"No feasible motion found (IPOPT: locally infeasible) after {iterations} iterations; "
                f"most violated: {worst_txt}. Check the gait, the timing and the goal.")
    if status == "cancelled":
        return f"Cancelled after {iterations} iterations."
    return f"IPOPT failed after {iterations} iterations: {ipopt_msg or 'unknown reason'} (largest violation: {worst_txt})."


def solve(scenario: Scenario, options: SolveOptions = SolveOptions(), progress: Callable | None = None,
          should_stop: Callable[[], bool] | None = None, x0: np.ndarray | None = None) -> SolveResult:
    """Solve a scenario.  ``progress(iteration, inf_pr, inf_du)`` is called every
    iteration; ``should_stop()`` returning True cancels (IPOPT User_Requested_Stop)."""
    # Imported here: cyipopt (with scipy) takes about 0.4 s to import, which the window
    # would otherwise pay at start-up; the window's solver process imports it early.
    import cyipopt

    t_start = time.perf_counter()
    nlp = QuadrupedNLP(scenario, options)
    nlp.progress, nlp.should_stop = progress, should_stop
    problem = cyipopt.Problem(n=nlp.n, m=nlp.m, problem_obj=nlp, lb=nlp.lb, ub=nlp.ub, cl=nlp.cl, cu=nlp.cu)
    opts = {"sb": "yes", "print_level": options.print_level, "max_iter": options.max_iter,
            "tol": options.tol, "constr_viol_tol": options.constr_viol_tol,
            "hessian_approximation": options.hessian, "mu_strategy": options.mu_strategy,
            # MUMPS's row/column scaling on top of its permuting scaling (IPOPT's default
            # 77) doubled the iterations on long horizons; the permuting scaling alone is
            # the fastest on every benchmark problem (BENCHMARKS.md).
            "mumps_scaling": 0}
    opts.update(options.extra_ipopt)
    for k, v in opts.items():
        problem.add_option(k, v)
    z0 = nlp.initial_guess() if x0 is None else np.clip(x0, nlp.lb, nlp.ub)
    z, info = problem.solve(z0)
    seconds = time.perf_counter() - t_start
    code = int(info["status"])
    raw_msg = info["status_msg"]
    ipopt_msg = raw_msg.decode() if isinstance(raw_msg, bytes) else str(raw_msg)
    status = STATUS_OF_IPOPT.get(code, "failed")
    viol = nlp.violations(z)
    xs, us = nlp.lay.split(z)
    log.info("solve %s: %s (%d), %d iterations, %.2f s", scenario.name, status, code, nlp.iterations, seconds)
    return SolveResult(status=status, ipopt_status=code, ipopt_message=ipopt_msg,
                       message=summary_message(status, nlp.iterations, seconds, viol, ipopt_msg),
                       iterations=nlp.iterations, solve_seconds=seconds, t=scenario.timing.times,
                       x=xs.copy(), u=us.copy(), contact=nlp.contact.copy(), violations=viol,
                       objective=float(info["obj_val"]), n_variables=nlp.n, n_constraints=nlp.m,
                       jac_nnz=nlp.jac.nnz, hess_nnz=nlp.hess.nnz)
