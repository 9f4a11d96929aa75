"""The numpy reference of the constraint groups computed by compiled kernels at run time
(``nlp/kernels.py``): the dynamics of both transcriptions, the foot boxes, the terrain's
edge terms and friction frame.  The kernels are the one definition the solver runs; these
blocks, written as whole-array numpy from the same equations, are what the tests hold them
to (``tests/test_kernels.py``, ``tests/test_kernels_accurate.py``), beside the finite
differences of ``tests/test_trajopt.py``.  ``reference(group)`` gives a group's reference: the
same object's state with these methods."""

from __future__ import annotations

import contextlib

import numpy as np

from quadruped_gui import srbd
from quadruped_gui.nlp import accurate, groups
from quadruped_gui.nlp.accurate import NROWS, POINTS
from quadruped_gui.nlp.sparse import MID_Q0, MID_W0, R_P, R_Q, R_Q_MID, R_V, R_W, R_W_MID, take_blocks
from quadruped_gui.srbd import FEET, N_LEGS, NB, P, Q, V, W, Model, foot_slice


# L(e_a) as a matrix, so that ``quat_step_cross`` is one matrix product.
_QBL = srbd.QUAT_BASIS_LEFT.transpose(1, 0, 2).reshape(4, 16)       # j, (a i)


class _Blocks:
    """``jac_values`` / ``hess_values`` from the parts, as the numpy groups had them."""

    def jac_values(self, *a):
        return take_blocks(self.jac, self.jac_parts(*a), self.name)

    def hess_values(self, *a):
        return take_blocks(self.hess, self.hess_parts(*a), self.name)


class DynamicsBlocks(_Blocks, groups.Dynamics):
    def values(self, xs, us):
        dt, m = self.dt, self.model
        x0, x1 = xs[:-1], xs[1:]
        c = np.empty((self.N, NB))
        c[:, P] = x1[:, P] - x0[:, P] - dt * x0[:, V]
        acc = us.reshape(self.N, N_LEGS, 3).sum(axis=1) / m.mass
        acc[:, 2] -= m.gravity
        c[:, V] = x1[:, V] - x0[:, V] - dt * acc
        e, _ = srbd.exp_step(x0[:, W], dt)
        c[:, Q] = x1[:, Q] - srbd.quat_mul(x0[:, Q], e)
        wdot = srbd.dynamics(m, x0, us)[:, W]
        c[:, W] = x1[:, W] - x0[:, W] - dt * wdot
        return c.ravel()

    def jac_parts(self, xs, us):
        dt = self.dt
        x0 = xs[:-1]
        a, b = srbd.jacobians(self.model, x0, us)
        e, je = srbd.exp_step(x0[:, W], dt)
        legs = range(N_LEGS)
        return {
            "p/p1": 1.0, "p/p0": -1.0, "p/v0": -dt,
            "v/v1": 1.0, "v/v0": -1.0, **{f"v/f{i}": -dt / self.model.mass for i in legs},
            "q/q1": 1.0, "q/q0": -srbd.quat_right(e), "q/w0": -srbd.quat_left(x0[:, Q]) @ je,
            "w/w1": 1.0, "w/w0": -np.eye(3) - dt * a[:, W, W], "w/q0": -dt * a[:, W, Q],
            "w/p0": -dt * a[:, W, P],
            **{f"w/foot{i}": -dt * a[:, W, foot_slice(i)] for i in legs},
            **{f"w/f{i}": -dt * b[:, W, 3 * i:3 * i + 3] for i in legs},
        }

    def hess_parts(self, xs, us, lam):
        dt, model = self.dt, self.model
        x0 = xs[:-1]
        lam = lam.reshape(self.N, NB)
        q, w = x0[:, Q], x0[:, W]
        p = x0[:, P]
        feet = x0[:, FEET].reshape(self.N, N_LEGS, 3)
        f = us.reshape(self.N, N_LEGS, 3)
        inertia = model.inertia_matrix
        # ω rows: λᵀ(−dt I⁻¹(Rᵀτ − ω×Iω)) = μᵀ(Rᵀτ − ω×Iω), μ = −dt I⁻¹ λ_ω
        mu = -dt * lam[:, W] @ model.inertia_inv.T
        tau = srbd.torque(x0, us)
        h_qq = 2.0 * srbd.rot_qq(tau, mu)
        g_qt = 2.0 * srbd.rot_wq(mu, q)  # ∂²/∂q∂τ (N, 4, 3)
        fh = srbd.hat(f)
        rh = srbd.hat(feet - p[:, None, :])
        nu = np.einsum("kij,kj->ki", srbd.quat_to_rot(q), mu)  # R μ
        nuh = srbd.hat(nu)
        muh = srbd.hat(mu)
        h_ww = muh @ inertia - inertia @ muh
        # q rows: −λ_qᵀ (q ⊗ e(ω))
        lq = lam[:, Q]
        e, je = srbd.exp_step(w, dt)
        wts = np.einsum("kji,kj->ki", srbd.quat_left(q), lq)  # L(q)ᵀ λ_q
        h_ww = h_ww - srbd.exp_step_hessian(w, dt, wts)
        h_qw = -np.einsum("aji,kj,kil->kal", srbd.QUAT_BASIS_LEFT, lq, je)
        legs = range(N_LEGS)
        return {
            "q0q0": h_qq, "q0p0": g_qt @ fh.sum(axis=1),
            **{f"q0foot{i}": -g_qt @ fh[:, i] for i in legs},
            **{f"q0f{i}": g_qt @ rh[:, i] for i in legs},
            **{f"foot{i}f{i}": -nuh for i in legs},
            **{f"p0f{i}": nuh for i in legs},
            "w0w0": h_ww, "q0w0": h_qw,
        }


class KinematicsBlocks(_Blocks, groups.Kinematics):
    def _rel(self, xs):
        return xs[:, FEET].reshape(self.K, N_LEGS, 3) - xs[:, None, P]

    def values(self, xs, us):
        rel = self._rel(xs)
        rot = srbd.quat_to_rot(xs[:, Q])
        return np.einsum("kji,klj->kli", rot, rel).ravel()

    def jac_parts(self, xs, us):
        rel = self._rel(xs)
        q = xs[:, Q]
        rt = np.swapaxes(srbd.quat_to_rot(q), -1, -2)
        dq = srbd.rot_t_dq(rel, q[:, None, :])  # (K, 4, 3, 4)
        out = {}
        for i in range(N_LEGS):
            out.update({f"{i}/q": dq[:, i], f"{i}/p": -rt, f"{i}/foot": rt})
        return out

    def hess_parts(self, xs, us, lam):
        rel = self._rel(xs)
        q = xs[:, Q]
        lam = lam.reshape(self.K, N_LEGS, 3)
        h_qq = 2.0 * srbd.rot_qq(rel, lam)  # (K, 4, 4, 4), per leg
        g = 2.0 * srbd.rot_wq(lam, q[:, None, :])  # (K, 4, 4, 3)
        out = {}
        for i in range(N_LEGS):
            out.update({f"{i}/qq": h_qq[:, i], f"{i}/qfoot": g[:, i], f"{i}/qp": -g[:, i]})
        return out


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


class AccurateDynamicsBlocks(_Blocks, accurate.AccurateDynamics):
    def _scheme(self):
        """The scheme's weights, from the module docstring: the torque centre p_k + c v_k + d g⃗
        of each point, the weights of g_s in the ω rows (alpha) and the ω_m rows (beta)."""
        h = self.dt
        grav = np.array([0.0, 0.0, -self.model.gravity])
        self.c = {"0": 0.0, "m": 0.5 * h, "1": h}
        self.d = {"0": 0.0 * grav, "m": h * h / 8.0 * grav, "1": h * h / 2.0 * grav}
        self.alpha = {"0": h / 6.0, "m": 4.0 * h / 6.0, "1": h / 6.0}
        self.beta = {"0": h / 8.0, "m": 0.0, "1": -h / 8.0}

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


_REFERENCES = {groups.Dynamics: DynamicsBlocks, groups.Kinematics: KinematicsBlocks,
               accurate.AccurateDynamics: AccurateDynamicsBlocks}


def reference(group):
    """The numpy reference of a kernel group: an object of the reference class sharing the
    group's state (its blocks, model, layout), or the group itself for a numpy group."""
    cls = _REFERENCES.get(type(group))
    if cls is None:
        return group
    ref = object.__new__(cls)
    ref.__dict__ = group.__dict__
    if hasattr(ref, "_scheme"):
        ref._scheme()
    return ref


# The terrain's edge terms and the friction frame ------------------------------------------

def _step4(d: np.ndarray, e: float):
    """The blended unit step (``height_map.step``) and its first three derivatives, for
    arrays ``d`` of any shape; ``e = 0``: the sharp step."""
    if e <= 0.0:
        zero = np.zeros_like(d)
        return (d >= 0.0).astype(float), zero, zero, zero
    t = np.clip(d / e + 0.5, 0.0, 1.0)
    u = 1.0 - t
    value = t * t * t * (t * (6.0 * t - 15.0) + 10.0)
    first = 30.0 * t * t * u * u / e
    second = 60.0 * t * u * (1.0 - 2.0 * t) / (e * e)
    third = np.where((t > 0.0) & (t < 1.0), 60.0 * (1.0 - 6.0 * t + 6.0 * t * t) / e ** 3, 0.0)
    return value, first, second, third


def _kink0(d: np.ndarray, e: float):
    """The blended kink's value (``height_map.ramp``): its derivatives are the step's."""
    if e <= 0.0:
        return np.maximum(d, 0.0)
    t = np.clip(d / e + 0.5, 0.0, 1.0)
    return np.where(d >= 0.5 * e, d, e * t ** 4 * (t * (t - 3.0) + 2.5))


def terms_evaluate(ts, x, y, third: bool = False):
    """``terrain_terms.TermSum.evaluate`` of ``ts`` in numpy, for arrays ``x``, ``y``."""
    self = ts
    c, s = ts.c, ts.s
    # the rotations of the local derivatives (along a, across b) to x, y, per term
    rot1 = np.array([[c, -s], [s, c]])                                   # (2 x/y, 2 a/b, T)
    rot2 = np.array([[c * c, -2 * c * s, s * s], [c * s, c * c - s * s, -c * s],
                          [s * s, 2 * c * s, c * c]])                          # xx, xy, yy from aa, ab, bb
    rot3 = np.array([[c ** 3, -3 * c * c * s, 3 * c * s * s, -s ** 3],
                          [c * c * s, c ** 3 - 2 * c * s * s, s ** 3 - 2 * c * c * s, c * s * s],
                          [c * s * s, 2 * c * c * s - s ** 3, c ** 3 - 2 * c * s * s, -c * c * s],
                          [s ** 3, 3 * s * s * c, 3 * s * c * c, c ** 3]])       # xxx, xxy, xyy, yyy
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    shape = x.shape
    x, y = x.reshape(-1, 1), y.reshape(-1, 1)
    a = x * self.c + y * self.s - self.at
    b = y * self.c - x * self.s
    p0, p1, p2, p3 = _step4(a, self.e_along)
    if self.any_kink:  # a kink's derivatives are the step's, one order down
        p0, p1, p2, p3 = (np.where(self.kink, _kink0(a, self.e_along), p0), np.where(self.kink, p0, p1),
                          np.where(self.kink, p1, p2), np.where(self.kink, p2, p3))
    lo, hi = _step4(b - self.lo, self.e_across), _step4(b - self.hi, self.e_across)
    w0, w1, w2, w3 = (lo[j] - hi[j] for j in range(4))
    cp0, cp1, cp2 = self.coef * p0, self.coef * p1, self.coef * p2
    h = (cp0 * w0).sum(axis=1)
    la, lb = cp1 * w0, cp0 * w1
    g = np.stack([(rot1[0, 0] * la + rot1[0, 1] * lb).sum(axis=1),
                  (rot1[1, 0] * la + rot1[1, 1] * lb).sum(axis=1)], axis=-1)
    loc2 = (cp2 * w0, cp1 * w1, cp0 * w2)
    hxx, hxy, hyy = ((r[0] * loc2[0] + r[1] * loc2[1] + r[2] * loc2[2]).sum(axis=1) for r in rot2)
    H = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -2)
    out = (h.reshape(shape), g.reshape(shape + (2,)), H.reshape(shape + (2, 2)))
    if not third:
        return out
    loc3 = (self.coef * p3 * w0, cp2 * w1, cp1 * w2, cp0 * w3)
    t = [(r[0] * loc3[0] + r[1] * loc3[1] + r[2] * loc3[2] + r[3] * loc3[3]).sum(axis=1) for r in rot3]
    T = np.empty((len(h), 2, 2, 2))
    T[:, 0, 0, 0] = t[0]
    T[:, 0, 0, 1] = T[:, 0, 1, 0] = T[:, 1, 0, 0] = t[1]
    T[:, 0, 1, 1] = T[:, 1, 0, 1] = T[:, 1, 1, 0] = t[2]
    T[:, 1, 1, 1] = t[3]
    return out + (T.reshape(shape + (2, 2, 2)),)


def _unit(m, dm, d2m):
    """``n = m/|m|`` (N, 3), ``∂n`` (N, 3, 2) and ``∂²n`` (N, 3, 2, 2) from ``m`` and its
    first and second derivatives in (x, y)."""
    r = np.linalg.norm(m, axis=-1)
    n = m / r[:, None]
    a = np.einsum("ni,nia->na", m, dm)                                  # m·m_a
    d = dm / r[:, None, None] - m[:, :, None] * a[:, None, :] / r[:, None, None] ** 3
    b = np.einsum("nia,nib->nab", dm, dm) + np.einsum("ni,niab->nab", m, d2m)  # m_a·m_b + m·m_ab
    r3, r5 = r[:, None, None, None] ** 3, r[:, None, None, None] ** 5
    d2 = (d2m / r[:, None, None, None]
          - (dm[:, :, :, None] * a[:, None, None, :] + dm[:, :, None, :] * a[:, None, :, None]) / r3
          - m[:, :, None, None] * b[:, None, :, :] / r3
          + 3.0 * m[:, :, None, None] * (a[:, :, None] * a[:, None, :])[:, None, :, :] / r5)
    return n, d, d2


def frame_from(g, hess, third):
    """``frame`` from the height's gradient (N, 2), Hessian (N, 2, 2) and third derivatives
    (N, 2, 2, 2): the three unit vectors normalised in one pass (N·3 of them)."""
    N = len(g)
    m = np.zeros((N, 3, 3))
    dm = np.zeros((N, 3, 3, 2))
    d2m = np.zeros((N, 3, 3, 2, 2))
    m[:, 0, :2] = -g                   # n ∝ (−h_x, −h_y, 1)
    m[:, 0, 2] = 1.0
    dm[:, 0, :2] = -hess
    d2m[:, 0, :2] = -third
    for i in range(2):                 # t1 ∝ (1, 0, h_x), t2 ∝ (0, 1, h_y)
        m[:, 1 + i, i] = 1.0
        m[:, 1 + i, 2] = g[:, i]
        dm[:, 1 + i, 2] = hess[:, i]
        d2m[:, 1 + i, 2] = third[:, i]
    n, d, d2 = _unit(m.reshape(3 * N, 3), dm.reshape(3 * N, 3, 2), d2m.reshape(3 * N, 3, 2, 2))
    return n.reshape(N, 3, 3), d.reshape(N, 3, 3, 2), d2.reshape(N, 3, 3, 2, 2)


@contextlib.contextmanager
def numpy_terrain():
    """The terrain's edge terms and friction frame by their numpy reference (instead of the
    kernels) while the block runs; a problem's terrain caches should be built inside it."""
    from quadruped_gui.nlp import terrain_groups, terrain_terms
    saved = terrain_terms.TermSum.evaluate, terrain_groups.frame_from
    terrain_terms.TermSum.evaluate = terms_evaluate
    terrain_groups.frame_from = frame_from
    try:
        yield
    finally:
        terrain_terms.TermSum.evaluate, terrain_groups.frame_from = saved


def numpy_arrays(nlp, z, lam, sigma):
    """(constraints, Jacobian values, Hessian values) of a problem with every kernel group
    replaced by its numpy reference (``reference``), assembled as the problem assembles."""
    args = nlp._args(z)
    refs = [reference(g) for g in nlp.groups]
    c = np.concatenate([r.values(*a) for r, a in zip(refs, args, strict=True)])
    jac = nlp.jac.values(np.concatenate([v for r, a in zip(refs, args) for v in r.jac_values(*a)]))
    parts = [sigma * nlp.reg.h_vals]
    for off, r, a in zip(nlp.offsets, refs, args):
        if r.hess:
            parts.extend(r.hess_values(*a, lam[off:off + r.n]))
    return c, jac, nlp.hess.values(np.concatenate(parts))


#: what ``numpy_groups`` puts of a reference class on its kernel group's class
_PATCHED = ("values", "jac_values", "hess_values", "jac_parts", "hess_parts", "_rel", "_args", "_stacked", "_psi")


@contextlib.contextmanager
def numpy_groups():
    """Every kernel group computed by its numpy reference while the block runs (the problems
    built inside it add their blocks as a numpy group's), the terrain's terms too: a solve
    by the reference, to compare with the kernels' solve."""
    saved = []
    for cls, ref in _REFERENCES.items():
        saved.append((cls, dict(cls.__dict__)))
        cls.has_kernels = False
        for name in _PATCHED:
            if hasattr(ref, name):
                setattr(cls, name, getattr(ref, name))
        if hasattr(ref, "_scheme"):  # (its weights, set up with each group)
            def init(self, *a, _init=cls.__init__, _scheme=ref._scheme, **k):
                _init(self, *a, **k)
                _scheme(self)
            cls.__init__ = init
    try:
        with numpy_terrain():
            yield
    finally:
        for cls, d in saved:
            for name in _PATCHED + ("has_kernels", "__init__"):
                if name in d:
                    setattr(cls, name, d[name])
                elif name in cls.__dict__:
                    delattr(cls, name)


def path(name: str):
    """A context for benchmarks comparing the two: "numpy" every kernel group by its numpy
    reference (``numpy_groups``), "kernels" as the solver runs."""
    return numpy_groups() if name == "numpy" else contextlib.nullcontext()
