"""Constraint groups of the NLP and its regulariser objective.

Each group is a small class: its rows ``n``, ``bounds()``, ``values(xs, us)`` (n,) and
its derivatives.  ``jac`` and ``hess`` are dicts of named ``Block`` s (declared once in
``__init__``); ``jac_parts`` / ``hess_parts`` return dicts of values under the same
names, and ``jac_values`` / ``hess_values`` pair the two by name.  Jacobian blocks have
rows local to the group; Hessian blocks use variable indices (lower triangle or not:
the assembler folds them).  ``xs`` (K, 25) states, ``us`` (K−1, 12) forces, ``lam``
(n,) the group's multipliers.

* ``Dynamics``: explicit Euler for p, v, ω, ``x_{k+1} − x_k − f(x_k, u_k)·dt = 0``, and
  the quaternion stepped on the unit sphere, ``q_{k+1} − q_k ⊗ exp(½ ω_k dt) = 0``;
* ``FinalOrientation``: vector part of ``q_goal⁻¹ ⊗ q_{K−1}`` = 0 (three equations;
  |q| is kept by the step and q_0 is fixed, so four would be rank-deficient);
* ``NoSlip``: ``p̄_i,k+1 − p̄_i,k = 0`` (x, y) for a leg in contact at k and k+1;
* ``Friction``: ``±f_x − μ f_z ≤ 0``, ``±f_y − μ f_z ≤ 0`` for a leg in contact at k;
* ``Kinematics``: ``lb_i ≤ R_kᵀ (p_i,k − p_k) ≤ ub_i`` for every knot and leg;
* ``UnitQuaternion`` (optional, redundant with the exponential step): ``q_kᵀ q_k = 1``.
"""

from __future__ import annotations

import numpy as np

from .. import srbd
from ..srbd import FEET, FEET0, N_LEGS, NB, NU, NX, P0, Q, Q0, V0, W0, Model
from . import kernels
from .sparse import INF, Block, Layout, take_blocks


class Group:
    """One constraint group: rows, bounds, values, Jacobian and Hessian blocks by name."""

    name = "group"
    n = 0
    needs_mid = False  # True: the methods also take the midpoint variables ys after us
    #: True: ``fill_values`` / ``add_jacobian`` / ``add_hessian`` (compiled kernels, the
    #: same numbers as the blocks) can stand in for the numpy methods (``kernels``)
    has_kernels = False
    #: True: the Jacobian's values never depend on the variables
    constant_jacobian = False

    def __init__(self):
        self.jac: dict[str, Block] = {}
        self.hess: dict[str, Block] = {}
        #: blocks (Jacobian or Hessian) declared at fewer positions than the group's
        #: others, by name: the indices of their positions among those (for the
        #: kernels' scatter plans, ``kernels.scatter_plan``)
        self.block_steps: dict[str, np.ndarray] = {}

    def bounds(self):
        return np.zeros(self.n), np.zeros(self.n)

    def values(self, xs, us) -> np.ndarray:
        raise NotImplementedError

    def jac_parts(self, xs, us) -> dict:
        raise NotImplementedError

    def hess_parts(self, xs, us, lam) -> dict:
        return {}

    def jac_values(self, xs, us) -> list[np.ndarray]:
        return take_blocks(self.jac, self.jac_parts(xs, us), self.name)

    def locate(self, row: int) -> tuple[int, int | None, str]:
        """Where row ``row`` of the group acts: (knot or step k, leg or None, unit)."""
        raise NotImplementedError

    def hess_values(self, xs, us, lam) -> list[np.ndarray]:
        return take_blocks(self.hess, self.hess_parts(xs, us, lam), self.name)

    def row_keys(self):
        """``(knot, key)`` (each (n,) int) of the rows: the knot (or interval start) each
        row belongs to, and its index inside that knot (leg, axis, …), so that warm
        starts can map multipliers onto other knots.  None: not mappable."""
        return None


class KernelGroup(Group):
    """A group whose rows, Jacobian and Hessian are computed by compiled kernels only
    (``kernels``: ``fill_values``, ``add_jacobian``, ``add_hessian``, each writing its declared
    blocks' entries in their order; their numpy reference is in ``tests/reference_blocks.py``).
    The problem adds them into its arrays through its scatter plans; ``values``,
    ``jac_values`` and ``hess_values`` give the same numbers as a group of numpy blocks does
    (the raw block values, in declared order) for the callers that want those."""

    has_kernels = True

    def _raw_plans(self):
        """The scatter plans onto the raw block order (entry c of position k → its index)."""
        if getattr(self, "_raw", None) is None:
            nj = sum(len(b.rows0) * len(b.pi) for b in self.jac.values())
            nh = sum(len(b.rows0) * len(b.pi) for b in self.hess.values())
            self._raw = (kernels.scatter_plan(self.jac, np.arange(nj), 0, self.block_steps), nj,
                         kernels.scatter_plan(self.hess, np.arange(nh), 0, self.block_steps), nh)
        return self._raw

    def values(self, *a) -> np.ndarray:
        out = np.empty(self.n)
        self.fill_values(*a, out)
        return out

    def jac_values(self, *a) -> list[np.ndarray]:
        plan, n, _, _ = self._raw_plans()
        out = np.zeros(n)
        self.add_jacobian(*a, plan, out)
        return [out]

    def hess_values(self, *a) -> list[np.ndarray]:
        _, _, plan, n = self._raw_plans()
        out = np.zeros(n)
        self.add_hessian(*a, plan, out)
        return [out]


class Dynamics(KernelGroup):
    """Rows per interval k (13), laid out as the body states ``[p, v, q, ω]``::

        p_{k+1} − p_k − v_k dt = 0
        v_{k+1} − v_k − (g + Σ f_i / m) dt = 0
        q_{k+1} − q_k ⊗ exp(½ ω_k dt) = 0
        ω_{k+1} − ω_k − I⁻¹ (R_kᵀ τ_k − ω_k × I ω_k) dt = 0
    """

    name = "dynamics"
    has_kernels = True

    def __init__(self, lay: Layout, model: Model, dt: float):
        super().__init__()
        self.lay, self.model, self.dt = lay, model, dt
        self._inertia = np.ascontiguousarray(model.inertia_matrix, dtype=float)
        self._inertia_inv = np.ascontiguousarray(model.inertia_inv, dtype=float)
        self.N = lay.K - 1
        self.n = NB * self.N
        k = np.arange(self.N)
        r = NB * k
        x0, x1, u0 = lay.x(k), lay.x(k + 1), lay.u(k)
        B = Block
        legs = range(N_LEGS)
        self.jac = {
            "p/p1": B(r + P0, x1 + P0, 3, 3, "diag"), "p/p0": B(r + P0, x0 + P0, 3, 3, "diag"),
            "p/v0": B(r + P0, x0 + V0, 3, 3, "diag"),
            "v/v1": B(r + V0, x1 + V0, 3, 3, "diag"), "v/v0": B(r + V0, x0 + V0, 3, 3, "diag"),
            **{f"v/f{i}": B(r + V0, u0 + 3 * i, 3, 3, "diag") for i in legs},
            "q/q1": B(r + Q0, x1 + Q0, 4, 4, "diag"), "q/q0": B(r + Q0, x0 + Q0, 4, 4),
            "q/w0": B(r + Q0, x0 + W0, 4, 3),
            "w/w1": B(r + W0, x1 + W0, 3, 3, "diag"), "w/w0": B(r + W0, x0 + W0, 3, 3),
            "w/q0": B(r + W0, x0 + Q0, 3, 4), "w/p0": B(r + W0, x0 + P0, 3, 3),
            **{f"w/foot{i}": B(r + W0, x0 + FEET0 + 3 * i, 3, 3) for i in legs},
            **{f"w/f{i}": B(r + W0, u0 + 3 * i, 3, 3) for i in legs},
        }
        self.hess = {
            "q0q0": B(x0 + Q0, x0 + Q0, 4, 4, "lower"),                                 # ω rows
            "q0p0": B(x0 + Q0, x0 + P0, 4, 3),
            **{f"q0foot{i}": B(x0 + Q0, x0 + FEET0 + 3 * i, 4, 3) for i in legs},
            **{f"q0f{i}": B(x0 + Q0, u0 + 3 * i, 4, 3) for i in legs},
            # (skew blocks: their zero diagonals stay declared; leaving them out changed
            # MUMPS's pivoting enough that pace with the unit-norm rows took 131 iterations, not 95)
            **{f"foot{i}f{i}": B(x0 + FEET0 + 3 * i, u0 + 3 * i, 3, 3) for i in legs},
            **{f"p0f{i}": B(x0 + P0, u0 + 3 * i, 3, 3) for i in legs},
            "w0w0": B(x0 + W0, x0 + W0, 3, 3, "lower"),                                 # ω rows and q rows
            "q0w0": B(x0 + Q0, x0 + W0, 4, 3),                                          # q rows
        }

    def row_keys(self):
        return np.repeat(np.arange(self.N), NB), np.tile(np.arange(NB), self.N)

    def fill_values(self, xs, us, out):
        m = self.model
        kernels.dynamics_values(xs, us, self.dt, m.mass, m.gravity, self._inertia, self._inertia_inv, out)

    def add_jacobian(self, xs, us, pos, out):
        kernels.dynamics_jacobian(xs, us, self.dt, self.model.mass, self._inertia, self._inertia_inv, pos, out)

    def add_hessian(self, xs, us, lam, pos, out):
        kernels.dynamics_hessian(xs, us, lam, self.dt, self._inertia, self._inertia_inv, pos, out)

    def locate(self, row):
        j = row % NB
        return row // NB, None, ("m" if j < 3 else "m/s" if j < 6 else "" if j < 10 else "rad/s")


class FinalOrientation(Group):
    """``vec(q_goal⁻¹ ⊗ q_{K−1}) = 0``: three linear equations pinning the final orientation."""

    name = "final_orientation"
    n = 3
    constant_jacobian = True

    def __init__(self, lay: Layout, q_goal: np.ndarray):
        super().__init__()
        self.M = srbd.quat_left(srbd.quat_conj(q_goal))[1:, :]  # (3, 4)
        self.col = lay.x(lay.K - 1, Q0)
        self.last = lay.K - 1
        self.jac = {"q": Block(np.array([0]), np.array([self.col]), 3, 4)}

    def row_keys(self):
        return np.full(3, self.col // NX), np.arange(3)

    def values(self, xs, us):
        return self.M @ xs[-1, Q]

    def locate(self, row):
        return self.last, None, ""

    def jac_parts(self, xs, us):
        return {"q": self.M[None]}


class NoSlip(Group):
    """``p̄_i,k+1 − p̄_i,k = 0`` (x, y) for every leg i in contact at knots k and k+1."""

    name = "no_slip"
    constant_jacobian = True

    def __init__(self, lay: Layout, contact: np.ndarray):
        super().__init__()
        k, i = np.nonzero(contact[:-1] & contact[1:])
        self.k, self.i = k, i
        self.n = 2 * len(k)
        r = 2 * np.arange(len(k))
        self.jac = {"foot1": Block(r, lay.x(k + 1, FEET0) + 3 * i, 2, 2, "diag"),
                    "foot0": Block(r, lay.x(k, FEET0) + 3 * i, 2, 2, "diag")}

    def row_keys(self):
        return np.repeat(self.k, 2), (2 * self.i[:, None] + np.arange(2)).ravel()

    def values(self, xs, us):
        feet = xs[:, FEET].reshape(-1, N_LEGS, 3)
        return (feet[self.k + 1, self.i, :2] - feet[self.k, self.i, :2]).ravel()

    def locate(self, row):
        return int(self.k[row // 2]), int(self.i[row // 2]), "m"

    def jac_parts(self, xs, us):
        return {"foot1": 1.0, "foot0": -1.0}


class Friction(Group):
    """Linearised pyramid, for every leg i in contact during interval k::

        f_x − μ f_z ≤ 0,  −f_x − μ f_z ≤ 0,  f_y − μ f_z ≤ 0,  −f_y − μ f_z ≤ 0
    """

    name = "friction"
    constant_jacobian = True

    def __init__(self, lay: Layout, contact: np.ndarray, mu: float):
        super().__init__()
        k, i = np.nonzero(contact[:-1])
        self.k, self.i = k, i
        self.n = 4 * len(k)
        self.M = np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu]])
        # (M's zeros stay declared: leaving them out changed MUMPS's pivoting enough that the
        # limited-memory solve of pace no longer converged in 500 iterations)
        self.jac = {"f": Block(4 * np.arange(len(k)), lay.u(k, 3 * i), 4, 3)}

    def bounds(self):
        return np.full(self.n, -INF), np.zeros(self.n)

    def row_keys(self):
        return np.repeat(self.k, 4), (4 * self.i[:, None] + np.arange(4)).ravel()

    def values(self, xs, us):
        f = us.reshape(-1, N_LEGS, 3)[self.k, self.i]
        return (f @ self.M.T).ravel()

    def locate(self, row):
        return int(self.k[row // 4]), int(self.i[row // 4]), "N"

    def jac_parts(self, xs, us):
        return {"f": self.M[None]}


class Kinematics(KernelGroup):
    """Foot boxes in the body frame, every knot k and leg i: ``lb_i ≤ R_kᵀ(p_i,k − p_k) ≤ ub_i``."""

    name = "kinematics"
    has_kernels = True

    def __init__(self, lay: Layout, model: Model):
        super().__init__()
        K = lay.K
        self.K = K
        self.n = 3 * N_LEGS * K
        self.lb = np.tile(model.foot_lower.ravel(), K)
        self.ub = np.tile(model.foot_upper.ravel(), K)
        k = np.arange(K)
        r = 3 * N_LEGS * k
        x = lay.x(k)
        B = Block
        for i in range(N_LEGS):
            self.jac.update({f"{i}/q": B(r + 3 * i, x + Q0, 3, 4), f"{i}/p": B(r + 3 * i, x + P0, 3, 3),
                             f"{i}/foot": B(r + 3 * i, x + FEET0 + 3 * i, 3, 3)})
            self.hess.update({f"{i}/qq": B(x + Q0, x + Q0, 4, 4, "lower"),
                              f"{i}/qfoot": B(x + Q0, x + FEET0 + 3 * i, 4, 3),
                              f"{i}/qp": B(x + Q0, x + P0, 4, 3)})

    def bounds(self):
        return self.lb, self.ub

    def row_keys(self):
        return np.repeat(np.arange(self.K), 3 * N_LEGS), np.tile(np.arange(3 * N_LEGS), self.K)

    def fill_values(self, xs, us, out):
        kernels.kinematics_values(xs, out)

    def add_jacobian(self, xs, us, pos, out):
        kernels.kinematics_jacobian(xs, pos, out)

    def add_hessian(self, xs, us, lam, pos, out):
        kernels.kinematics_hessian(xs, lam, pos, out)

    def locate(self, row):
        return row // (3 * N_LEGS), (row % (3 * N_LEGS)) // 3, "m"


class UnitQuaternion(Group):
    """``q_kᵀ q_k − 1 = 0`` for k = 1 … K−1 (the seed's; redundant with the exp step)."""

    name = "unit_quaternion"

    def __init__(self, lay: Layout):
        super().__init__()
        self.k = np.arange(1, lay.K)
        self.n = len(self.k)
        self.jac = {"q": Block(np.arange(self.n), lay.x(self.k, Q0), 1, 4)}
        self.hess = {"qq": Block(lay.x(self.k, Q0), lay.x(self.k, Q0), 4, 4, "diag")}

    def row_keys(self):
        return self.k.copy(), np.zeros(self.n, dtype=int)

    def values(self, xs, us):
        q = xs[self.k, Q]
        return np.einsum("ki,ki->k", q, q) - 1.0

    def locate(self, row):
        return int(self.k[row]), None, ""

    def jac_parts(self, xs, us):
        return {"q": 2.0 * xs[self.k, None, Q]}

    def hess_parts(self, xs, us, lam):
        return {"qq": 2.0 * lam[:, None, None] * np.eye(4)}


# --------------------------------------------------------------------------------------
# Objective.


class Regulariser:
    """Quadratic regulariser of smoothness and effort, forces scaled by m g::

        J = w_f dt Σ_k |f_k/mg|² + w_df Σ_k |(f_{k+1} − f_k)/mg|²
            + w_ω dt Σ_k |ω_k|² + w_dω Σ_k |ω_{k+1} − ω_k|²
            + w_q dt Σ_k |q_k − q̄_k|²        (q̄: the slerp from start to goal)

    With all weights zero this is the seed's pure feasibility problem.  The Hessian is
    constant (diagonal plus the couplings of consecutive knots): ``h_rows``, ``h_cols``,
    ``h_vals``.
    """

    name = "objective"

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
        keep = np.concatenate(vals) != 0.0  # no explicit zeros (a weight of 0) in the KKT matrix
        self.h_rows = np.concatenate(rows)[keep]
        self.h_cols = np.concatenate(cols)[keep]
        self.h_vals = np.concatenate(vals)[keep]

    def value(self, z) -> float:
        if not self.active:
            return 0.0
        total = 0.0
        for idx, ref, ca, cb in self.terms:  # (slices, not np.diff: the same numbers, less overhead)
            v = z[idx]
            e = v - ref
            term = ca * np.sum(e * e)
            if cb:
                d = v[1:] - v[:-1]
                term = term + cb * np.sum(d * d)
            total += term
        return float(total)

    def gradient(self, z) -> np.ndarray:
        g = np.zeros_like(z)
        for idx, ref, ca, cb in self.terms:
            v = z[idx]
            gv = 2.0 * ca * (v - ref)
            if cb and len(v) > 1:
                d = v[1:] - v[:-1]
                gv[1:] += 2.0 * cb * d
                gv[:-1] -= 2.0 * cb * d
            g[idx] += gv
        return g
