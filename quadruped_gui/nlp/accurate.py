"""The ``accurate`` transcription of the dynamics: exact translation, Hermite–Simpson rotation.

Over a step the forces ``f_i`` and the feet ``p_i`` are held (zero-order hold, as the
plan is meant and as ``check`` integrates it), so the linear acceleration
``a = Σ f_i / m + g`` is constant and the translation is exact::

    p_{k+1} − p_k − v_k h − ½ a h² = 0,     v_{k+1} − v_k − a h = 0.

The CoM then moves under the feet as ``p(t) = p_k + v_k t + ½ a t²``, so the torque
``τ(t) = Σ (p_i − p(t)) × f_i`` changes within the step; as ``a ∥ F = Σ f_i`` up to
gravity, ``p(t) × F = (p_k + v_k t + ½ g t²) × F``.  The rotation ``(q, ω)`` is
collocated by Hermite–Simpson with a midpoint ``y_k = [q_m (4), ω_m (3)]`` (extra
variables, one per interval), ``g(t, q, ω) = I⁻¹(R(q)ᵀ τ(t) − ω × I ω)``::

    ω_{k+1} − ω_k − h/6 (g_0 + 4 g_m + g_1) = 0
    ω_m − ½(ω_k + ω_{k+1}) − h/8 (g_0 − g_1) = 0
    q_{k+1} − q_k ⊗ exp(½ h ψ_1),   ψ_1 = (ω_k + 4 ω_m + ω_{k+1})/6 + h/24 · ω_k × ω_{k+1}
    q_m − q_k ⊗ exp(½ h ψ_m),       ψ_m = (5 ω_k + 8 ω_m − ω_{k+1})/24

with ``g_0 = g(0, q_k, ω_k)``, ``g_m = g(h/2, q_m, ω_m)``, ``g_1 = g(h, q_{k+1}, ω_{k+1})``.
ψ_1 is Simpson's rule for the body rate plus the Magnus commutator term of the turn
within the step; ψ_m integrates the Hermite interpolant of ω to the midpoint.  Both
quaternion steps stay on the unit sphere.  Rows per interval (20):
``[p (3), v (3), q (4), ω (3), ω_m (3), q_m (4)]``.  Jacobian and Hessian are exact.
"""

from __future__ import annotations

import re

import numpy as np

from ..srbd import FEET0, N_LEGS, P0, Q, Q0, V0, W, W0, Model
from . import kernels
from .groups import KernelGroup
from .sparse import MID_Q0, MID_W0, N_MID, NROWS_ACCURATE as NROWS, R_P, R_Q, R_Q_MID, R_V, R_W, Block, Layout

# The three evaluation points of the rate g: 0, the midpoint, the end.  ``c``: the CoM
# position used for the torque is ``p_k + c v_k + d g⃗`` (see the module docstring).
POINTS = ("0", "m", "1")


class AccurateDynamics(KernelGroup):
    """The dynamics rows of the ``accurate`` transcription (see the module docstring)."""

    name = "dynamics"
    needs_mid = True
    has_kernels = True

    def __init__(self, lay: Layout, model: Model, dt: float, contact: np.ndarray | None = None):
        """``contact`` (K, 4) bool: legs in contact at knot k push during step k; a leg
        in the air has its force fixed to zero by the variable bounds (IPOPT then takes
        it as a parameter), so its feet and force blocks are declared only for the steps
        where it pushes.  None: every leg at every step."""
        super().__init__()
        assert lay.n_mid == N_MID
        self.lay, self.model, self.dt = lay, model, dt
        self._inertia = np.ascontiguousarray(model.inertia_matrix, dtype=float)
        self._inertia_inv = np.ascontiguousarray(model.inertia_inv, dtype=float)
        self.N = N = lay.K - 1
        self.n = NROWS * N
        k = np.arange(N)
        r = NROWS * k
        x0, x1, u0, y0 = lay.x(k), lay.x(k + 1), lay.u(k), lay.mid(k)
        pushes = np.ones((N, N_LEGS), bool) if contact is None else np.asarray(contact[:-1], bool)
        self.steps = ks = [np.nonzero(pushes[:, i])[0] for i in range(N_LEGS)]  # steps where leg i pushes
        # the (q, ω) variables of each point (the scheme's weights are the kernels',
        # ``kernels._acc_weights``)
        self.qcol = {"0": x0 + Q0, "m": y0 + MID_Q0, "1": x1 + Q0}
        self.wcol = {"0": x0 + W0, "m": y0 + MID_W0, "1": x1 + W0}
        B = Block
        legs = range(N_LEGS)
        rw = r + R_W  # the six rows ω, ω_m
        jac = {
            "p/p1": B(r + R_P, x1 + P0, 3, 3, "diag"), "p/p0": B(r + R_P, x0 + P0, 3, 3, "diag"),
            "p/v0": B(r + R_P, x0 + V0, 3, 3, "diag"),
            **{f"p/f{i}": B(r[ks[i]] + R_P, u0[ks[i]] + 3 * i, 3, 3, "diag") for i in legs},
            "v/v1": B(r + R_V, x1 + V0, 3, 3, "diag"), "v/v0": B(r + R_V, x0 + V0, 3, 3, "diag"),
            **{f"v/f{i}": B(r[ks[i]] + R_V, u0[ks[i]] + 3 * i, 3, 3, "diag") for i in legs},
            "q/q1": B(r + R_Q, x1 + Q0, 4, 4, "diag"), "q/q0": B(r + R_Q, x0 + Q0, 4, 4),
            **{f"q/w{s}": B(r + R_Q, self.wcol[s], 4, 3) for s in POINTS},
            "qm/qm": B(r + R_Q_MID, y0 + MID_Q0, 4, 4, "diag"), "qm/q0": B(r + R_Q_MID, x0 + Q0, 4, 4),
            **{f"qm/w{s}": B(r + R_Q_MID, self.wcol[s], 4, 3) for s in POINTS},
            **{f"w/w{s}": B(rw, self.wcol[s], 6, 3) for s in POINTS},
            **{f"w/q{s}": B(rw, self.qcol[s], 6, 4) for s in POINTS},
            "w/p0": B(rw, x0 + P0, 6, 3), "w/v0": B(rw, x0 + V0, 6, 3),
            **{f"w/foot{i}": B(rw[ks[i]], x0[ks[i]] + FEET0 + 3 * i, 6, 3) for i in legs},
            **{f"w/f{i}": B(rw[ks[i]], u0[ks[i]] + 3 * i, 6, 3) for i in legs},
        }
        self.jac = jac
        hess = {}
        for s in POINTS:  # the rate terms, per evaluation point
            q = self.qcol[s]
            hess[f"q{s}q{s}"] = B(q, q, 4, 4, "lower")
            hess[f"q{s}p0"] = B(q, x0 + P0, 4, 3)
            if s != "0":
                hess[f"q{s}v0"] = B(q, x0 + V0, 4, 3)
            for i in legs:
                hess[f"q{s}foot{i}"] = B(q[ks[i]], x0[ks[i]] + FEET0 + 3 * i, 4, 3)
                hess[f"q{s}f{i}"] = B(q[ks[i]], u0[ks[i]] + 3 * i, 4, 3)
        for i in legs:
            hess[f"foot{i}f{i}"] = B(x0[ks[i]] + FEET0 + 3 * i, u0[ks[i]] + 3 * i, 3, 3)
            hess[f"p0f{i}"] = B(x0[ks[i]] + P0, u0[ks[i]] + 3 * i, 3, 3)
            hess[f"v0f{i}"] = B(x0[ks[i]] + V0, u0[ks[i]] + 3 * i, 3, 3)
        # ω–ω (rate gyroscopic terms and both quaternion steps) and q_k–ω (quaternion steps)
        for a, s in enumerate(POINTS):
            for t in POINTS[:a + 1]:
                hess[f"w{s}w{t}"] = B(self.wcol[s], self.wcol[t], 3, 3, "lower" if s == t else "dense")
            hess[f"q0w{s}"] = B(x0 + Q0, self.wcol[s], 4, 3)
        self.hess = hess
        # the per-leg blocks (names ending in f{i} or foot{i}), declared at the steps
        # where leg i pushes: where the kernels' scatter plans put them
        self.block_steps = {name: ks[int(m.group(1))] for name in (*jac, *hess)
                            if (m := re.fullmatch(r".*f(?:oot)?(\d)", name))}

    # The compiled kernels (``kernels``: the same numbers as the blocks) ----------------
    def fill_values(self, xs, us, ys, out):
        m = self.model
        kernels.accurate_values(xs, us, ys, self.dt, m.mass, m.gravity, self._inertia, self._inertia_inv, out)

    def add_jacobian(self, xs, us, ys, pos, out):
        m = self.model
        kernels.accurate_jacobian(xs, us, ys, self.dt, m.mass, m.gravity, self._inertia, self._inertia_inv,
                                  pos, out)

    def add_hessian(self, xs, us, ys, lam, pos, out):
        kernels.accurate_hessian(xs, us, ys, lam, self.dt, self.model.gravity, self._inertia,
                                 self._inertia_inv, pos, out)

    # The pieces ----------------------------------------------------------------------
    def locate(self, row):
        j = row % NROWS
        unit = ("m" if j < R_V else "m/s" if j < R_Q else "" if j < R_W else "rad/s" if j < R_Q_MID else "")
        return row // NROWS, None, unit


def mid_guess(xs: np.ndarray) -> np.ndarray:
    """A starting midpoint (K−1, 7) for states (K, 25): the normalised mean quaternion
    and the mean body rate of each interval's ends."""
    q = 0.5 * (xs[:-1, Q] + xs[1:, Q])
    q /= np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    w = 0.5 * (xs[:-1, W] + xs[1:, W])
    return np.concatenate([q, w], axis=1)
