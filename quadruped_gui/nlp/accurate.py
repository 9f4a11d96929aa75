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

from .. import srbd
from ..srbd import FEET, FEET0, N_LEGS, P, P0, Q, Q0, V, V0, W, W0, Model
from . import kernels
from .groups import Group
from .sparse import (MID_Q0, MID_W0, N_MID, NROWS_ACCURATE as NROWS, R_P, R_Q, R_Q_MID, R_V, R_W, R_W_MID,
                     Block, Layout, take_blocks)

# The three evaluation points of the rate g: 0, the midpoint, the end.  ``c``: the CoM
# position used for the torque is ``p_k + c v_k + d g⃗`` (see the module docstring).
POINTS = ("0", "m", "1")


# L(e_a) as a matrix, so that ``quat_step_cross`` is one matrix product.
_QBL = srbd.QUAT_BASIS_LEFT.transpose(1, 0, 2).reshape(4, 16)       # j, (a i)


def _cross(a, b):
    """a × b along the last axis (a lean ``np.cross``)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_step_cross(lam, je):
    """``∂²(−λᵀ (q ⊗ e(ψ)))/∂q∂ψ`` (N, 4, 3) for λ (N, 4) and ``∂e/∂ψ`` (N, 4, 3)."""
    return -(lam @ _QBL).reshape(len(lam), 4, 4) @ je


def rate(model: Model, pos, q, w, feet, us):
    """``g = I⁻¹(R(q)ᵀ τ − ω × Iω)`` (N, 3), τ about ``pos`` (N, 3) from feet (N, 12) and forces (N, 12)."""
    n = len(q)
    tau = _cross(feet.reshape(n, N_LEGS, 3) - pos[:, None, :], us.reshape(n, N_LEGS, 3)).sum(axis=1)
    tau_b = (srbd.quat_to_rot(q).transpose(0, 2, 1) @ tau[:, :, None])[:, :, 0]
    return (tau_b - _cross(w, w @ model.inertia_matrix.T)) @ model.inertia_inv.T


def rate_jacobian(model: Model, pos, q, w, feet, us) -> dict:
    """Blocks of ``∂g/∂·`` (N, 3, ·) by argument: "pos", "q", "w", "feet" (all four, 12
    columns), "f" (all four forces, 12 columns)."""
    n = len(q)
    inertia, inv = model.inertia_matrix, model.inertia_inv
    m = inv @ np.swapaxes(srbd.quat_to_rot(q), -1, -2)  # I⁻¹ Rᵀ (N, 3, 3)
    f = us.reshape(n, N_LEGS, 3)
    fh = srbd.hat(f)
    rh = srbd.hat(feet.reshape(n, N_LEGS, 3) - pos[:, None, :])
    tau = _cross(feet.reshape(n, N_LEGS, 3) - pos[:, None, :], f).sum(axis=1)
    def legs_side_by_side(blocks):  # (N, 4, 3, 3) → (N, 3, 12)
        return np.swapaxes(blocks, 1, 2).reshape(n, 3, 3 * N_LEGS)

    return {"pos": m @ fh.sum(axis=1), "q": inv @ srbd.rot_t_dq(tau, q),
            "w": inv @ (srbd.hat(w @ inertia.T) - srbd.hat(w) @ inertia),
            "feet": legs_side_by_side(-m[:, None] @ fh), "f": legs_side_by_side(m[:, None] @ rh)}


def rate_hessian(model: Model, pos, q, w, feet, us, lam) -> dict:
    """Non-zero blocks of ``∂²(λᵀ g)`` by argument pair, λ (N, 3): "qq", "qpos", "ww",
    "qfeet", "qf" (N, 4, 12: the four legs side by side), and "footf", "posf" (N, 3, 3:
    the same for every leg i, ``∂²/∂p_i∂f_i`` and ``∂²/∂pos∂f_i``)."""
    n = len(q)
    inertia = model.inertia_matrix
    mu = lam @ model.inertia_inv.T
    f = us.reshape(n, N_LEGS, 3)
    tau = _cross(feet.reshape(n, N_LEGS, 3) - pos[:, None, :], f).sum(axis=1)
    h_qq = 2.0 * srbd.rot_qq(tau, mu)
    g_qt = 2.0 * srbd.rot_wq(mu, q)  # ∂²/∂q∂τ (N, 4, 3)
    fh = srbd.hat(f)
    rh = srbd.hat(feet.reshape(n, N_LEGS, 3) - pos[:, None, :])
    nuh = srbd.hat(np.einsum("kij,kj->ki", srbd.quat_to_rot(q), mu))
    muh = srbd.hat(mu)
    return {"qq": h_qq, "qpos": g_qt @ fh.sum(axis=1), "ww": muh @ inertia - inertia @ muh,
            "qfeet": np.swapaxes(-g_qt[:, None] @ fh, 1, 2).reshape(n, 4, 3 * N_LEGS),
            "qf": np.swapaxes(g_qt[:, None] @ rh, 1, 2).reshape(n, 4, 3 * N_LEGS),
            "footf": -nuh, "posf": nuh}


class AccurateDynamics(Group):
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
        h = dt
        self.N = N = lay.K - 1
        self.n = NROWS * N
        k = np.arange(N)
        r = NROWS * k
        x0, x1, u0, y0 = lay.x(k), lay.x(k + 1), lay.u(k), lay.mid(k)
        pushes = np.ones((N, N_LEGS), bool) if contact is None else np.asarray(contact[:-1], bool)
        self.steps = ks = [np.nonzero(pushes[:, i])[0] for i in range(N_LEGS)]  # steps where leg i pushes
        grav = np.array([0.0, 0.0, -model.gravity])
        # torque centre p_k + c v_k + d g⃗ and the (q, ω) variables of each point
        self.c = {"0": 0.0, "m": 0.5 * h, "1": h}
        self.d = {"0": 0.0 * grav, "m": h * h / 8.0 * grav, "1": h * h / 2.0 * grav}
        self.qcol = {"0": x0 + Q0, "m": y0 + MID_Q0, "1": x1 + Q0}
        self.wcol = {"0": x0 + W0, "m": y0 + MID_W0, "1": x1 + W0}
        # weights of g_s in the ω rows and in the ω_m rows
        self.alpha = {"0": h / 6.0, "m": 4.0 * h / 6.0, "1": h / 6.0}
        self.beta = {"0": h / 8.0, "m": 0.0, "1": -h / 8.0}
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
    def _args(self, xs, us, ys):
        x0, x1 = xs[:-1], xs[1:]
        pos = {s: x0[:, P] + self.c[s] * x0[:, V] + self.d[s] for s in POINTS}
        q = {"0": x0[:, Q], "m": ys[:, MID_Q0:MID_Q0 + 4], "1": x1[:, Q]}
        w = {"0": x0[:, W], "m": ys[:, MID_W0:MID_W0 + 3], "1": x1[:, W]}
        return pos, q, w, x0[:, FEET]

    def _stacked(self, fn, pos, q, w, feet, us, *extra):
        """``fn`` of the three points in one call on (3N) rows, split back by point."""
        cat = [np.concatenate([d[s] for s in POINTS]) for d in (pos, q, w)]
        more = [np.concatenate([e[s] for s in POINTS]) for e in extra]
        out = fn(self.model, *cat, np.tile(feet, (3, 1)), np.tile(us, (3, 1)), *more)
        n = self.N
        if isinstance(out, dict):
            return {s: {key: v[a * n:(a + 1) * n] for key, v in out.items()} for a, s in enumerate(POINTS)}
        return {s: out[a * n:(a + 1) * n] for a, s in enumerate(POINTS)}

    def _psi(self, w):
        """ψ_1, ψ_m (N, 3) and their Jacobians by ω point (N, 3, 3)."""
        h = self.dt
        eye = np.eye(3)
        psi1 = (w["0"] + 4.0 * w["m"] + w["1"]) / 6.0 + (h / 24.0) * _cross(w["0"], w["1"])
        j1 = {"0": eye / 6.0 - (h / 24.0) * srbd.hat(w["1"]), "m": 4.0 / 6.0 * eye,
              "1": eye / 6.0 + (h / 24.0) * srbd.hat(w["0"])}
        psim = (5.0 * w["0"] + 8.0 * w["m"] - w["1"]) / 24.0
        jm = {"0": 5.0 / 24.0, "m": 8.0 / 24.0, "1": -1.0 / 24.0}
        return psi1, j1, psim, jm

    def values(self, xs, us, ys):
        h, m = self.dt, self.model
        pos, q, w, feet = self._args(xs, us, ys)
        x0, x1 = xs[:-1], xs[1:]
        acc = us.reshape(self.N, N_LEGS, 3).sum(axis=1) / m.mass
        acc[:, 2] -= m.gravity
        g = self._stacked(rate, pos, q, w, feet, us)
        psi1, _, psim, _ = self._psi(w)
        e1, _ = srbd.exp_step(psi1, h)
        em, _ = srbd.exp_step(psim, h)
        c = np.empty((self.N, NROWS))
        c[:, R_P:R_P + 3] = x1[:, P] - x0[:, P] - h * x0[:, V] - 0.5 * h * h * acc
        c[:, R_V:R_V + 3] = x1[:, V] - x0[:, V] - h * acc
        c[:, R_Q:R_Q + 4] = x1[:, Q] - srbd.quat_mul(x0[:, Q], e1)
        c[:, R_W:R_W + 3] = w["1"] - w["0"] - sum(self.alpha[s] * g[s] for s in POINTS)
        c[:, R_W_MID:R_W_MID + 3] = w["m"] - 0.5 * (w["0"] + w["1"]) - sum(self.beta[s] * g[s] for s in POINTS)
        c[:, R_Q_MID:R_Q_MID + 4] = q["m"] - srbd.quat_mul(x0[:, Q], em)
        return c.ravel()

    def locate(self, row):
        j = row % NROWS
        unit = ("m" if j < R_V else "m/s" if j < R_Q else "" if j < R_W else "rad/s" if j < R_Q_MID else "")
        return row // NROWS, None, unit

    def jac_parts(self, xs, us, ys):
        h, m = self.dt, self.model
        pos, q, w, feet = self._args(xs, us, ys)
        G = self._stacked(rate_jacobian, pos, q, w, feet, us)

        def one(s, key):
            """(N, 6, ·) of the rate term at point s only."""
            blk = G[s][key]
            return np.concatenate([-self.alpha[s] * blk, -self.beta[s] * blk], axis=1)

        eye3 = np.eye(3)
        ident = {"0": (-eye3, -0.5 * eye3), "m": (0.0 * eye3, eye3), "1": (eye3, -0.5 * eye3)}
        psi1, j1, psim, jm = self._psi(w)
        e1, je1 = srbd.exp_step(psi1, h)
        em, jem = srbd.exp_step(psim, h)
        lq = srbd.quat_left(q["0"])
        legs = range(N_LEGS)
        parts = {
            "p/p1": 1.0, "p/p0": -1.0, "p/v0": -h, **{f"p/f{i}": -0.5 * h * h / m.mass for i in legs},
            "v/v1": 1.0, "v/v0": -1.0, **{f"v/f{i}": -h / m.mass for i in legs},
            "q/q1": 1.0, "q/q0": -srbd.quat_right(e1),
            **{f"q/w{s}": -lq @ je1 @ j1[s] for s in POINTS},
            "qm/qm": 1.0, "qm/q0": -srbd.quat_right(em),
            **{f"qm/w{s}": -jm[s] * (lq @ jem) for s in POINTS},
        }
        for s in POINTS:
            top, bottom = ident[s]
            parts[f"w/w{s}"] = one(s, "w") + np.concatenate([top, bottom], axis=0)[None]
            parts[f"w/q{s}"] = one(s, "q")
        parts["w/p0"] = np.concatenate([-sum(self.alpha[s] * G[s]["pos"] for s in POINTS),
                                        -sum(self.beta[s] * G[s]["pos"] for s in POINTS)], axis=1)
        parts["w/v0"] = np.concatenate([-sum(self.alpha[s] * self.c[s] * G[s]["pos"] for s in POINTS),
                                        -sum(self.beta[s] * self.c[s] * G[s]["pos"] for s in POINTS)], axis=1)
        for key, name in (("feet", "foot"), ("f", "f")):
            both = np.concatenate([-sum(self.alpha[s] * G[s][key] for s in POINTS),
                                   -sum(self.beta[s] * G[s][key] for s in POINTS)], axis=1)
            for i, ki in enumerate(self.steps):
                parts[f"w/{name}{i}"] = both[ki][:, :, 3 * i:3 * i + 3]
        return parts

    def hess_parts(self, xs, us, ys, lam):
        h = self.dt
        pos, q, w, feet = self._args(xs, us, ys)
        lam = lam.reshape(self.N, NROWS)
        lw, lwm = lam[:, R_W:R_W + 3], lam[:, R_W_MID:R_W_MID + 3]
        lq, lqm = lam[:, R_Q:R_Q + 4], lam[:, R_Q_MID:R_Q_MID + 4]
        parts = {}
        # rate terms: the multiplier of g_s is −(α_s λ_ω + β_s λ_m)
        Hs = self._stacked(rate_hessian, pos, q, w, feet, us,
                           {s: -(self.alpha[s] * lw + self.beta[s] * lwm) for s in POINTS})
        for s in POINTS:
            H = Hs[s]
            parts[f"q{s}q{s}"] = H["qq"]
            parts[f"q{s}p0"] = H["qpos"]
            if s != "0":
                parts[f"q{s}v0"] = self.c[s] * H["qpos"]
            for i, ki in enumerate(self.steps):
                parts[f"q{s}foot{i}"] = H["qfeet"][ki][:, :, 3 * i:3 * i + 3]
                parts[f"q{s}f{i}"] = H["qf"][ki][:, :, 3 * i:3 * i + 3]
        footf = sum(Hs[s]["footf"] for s in POINTS)
        posf = sum(Hs[s]["posf"] for s in POINTS)
        posf_v = sum(self.c[s] * Hs[s]["posf"] for s in POINTS)
        for i, ki in enumerate(self.steps):
            parts[f"foot{i}f{i}"] = footf[ki]
            parts[f"p0f{i}"] = posf[ki]
            parts[f"v0f{i}"] = posf_v[ki]
        # the quaternion steps: −λᵀ (q_k ⊗ exp(½ h ψ(ω)))
        psi1, j1, psim, jm = self._psi(w)
        left = srbd.quat_left(q["0"])
        ww = {}
        qw = {s: 0.0 for s in POINTS}
        for lamq, psi, jac in ((lq, psi1, j1), (lqm, psim, {s: jm[s] * np.eye(3) for s in POINTS})):
            e, je = srbd.exp_step(psi, h)
            wts = np.einsum("kji,kj->ki", left, lamq)  # L(q_k)ᵀ λ
            hpsi = srbd.exp_step_hessian(psi, h, wts)
            h_qpsi = quat_step_cross(lamq, je)  # ∂²/∂q_k∂ψ (N, 4, 3)
            for a, s in enumerate(POINTS):
                qw[s] = qw[s] + h_qpsi @ jac[s]
                for t in POINTS[:a + 1]:
                    ww[s, t] = ww.get((s, t), 0.0) - np.swapaxes(jac[s], -1, -2) @ hpsi @ jac[t]
            if lamq is lq:  # the commutator term h/24 · ω_k × ω_{k+1} of ψ_1
                cvec = np.einsum("kai,ka->ki", je, wts)  # ∂(wtsᵀ e)/∂ψ (N, 3)
                ww["1", "0"] = ww["1", "0"] - (h / 24.0) * srbd.hat(cvec)
        for s in POINTS:
            ww[s, s] = ww[s, s] + Hs[s]["ww"]
        for a, s in enumerate(POINTS):
            for t in POINTS[:a + 1]:
                parts[f"w{s}w{t}"] = ww[s, t]
            parts[f"q0w{s}"] = qw[s]
        return parts

    def jac_values(self, xs, us, ys):
        return take_blocks(self.jac, self.jac_parts(xs, us, ys), self.name)

    def hess_values(self, xs, us, ys, lam):
        return take_blocks(self.hess, self.hess_parts(xs, us, ys, lam), self.name)


def mid_guess(xs: np.ndarray) -> np.ndarray:
    """A starting midpoint (K−1, 7) for states (K, 25): the normalised mean quaternion
    and the mean body rate of each interval's ends."""
    q = 0.5 * (xs[:-1, Q] + xs[1:, Q])
    q /= np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    w = 0.5 * (xs[:-1, W] + xs[1:, W])
    return np.concatenate([q, w], axis=1)
