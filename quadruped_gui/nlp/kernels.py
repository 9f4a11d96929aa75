"""The per-knot kernels of the dynamics (Euler and accurate), the foot boxes and the
terrain's edge terms and friction frame: the one definition of those rows that the solver
runs (docs/decisions/maths-once.md).

Each kernel computes its group's rows, or adds its Jacobian or Hessian entries straight
into IPOPT's value buffers, in one loop over the knots.  The state's layout is ``srbd``'s
(``P0``, ``V0``, ``Q0``, ``W0``, ``FEET0``, ``NB``, ``N_LEGS``), the accurate transcription's
rows and midpoints are ``sparse``'s, and a kernel writes, per knot, the entries of its
group's declared blocks in their declared order (dense blocks row by row, ``diag`` blocks
their diagonal, ``lower`` blocks ``np.tril_indices`` order).  ``scatter_plan`` maps those
onto the assembled structure, its width taken from the declared blocks: a kernel whose
count of entries differs raises.  Blocks declared at fewer knots than their group's
others (the accurate dynamics' per-leg blocks, at the steps where the leg pushes) are
written at every knot and left out where the plan holds −1.  Their numpy reference, the
same equations as whole-array numpy, is in ``tests/reference_blocks.py``:
``tests/test_kernels.py`` and ``tests/test_kernels_accurate.py`` hold every kernel to it on
random points, and ``tests/test_trajopt.py`` to finite differences.

The functions are plain Python, compiled once per process by ``activate``: ahead of time,
once per install, into an extension module (``kernels_aot``: numba's ``pycc``, about half a
minute the first time, then imported in under a millisecond without numba); where that
module cannot be built (no C compiler), just in time by numba (its import and cache cost
a process about a second); where numba cannot compile them either, they run uncompiled
(correct, slow; a warning in the log).  ``QUADRUPED_GUI_KERNELS=jit`` compiles them just
in time, ``QUADRUPED_GUI_KERNELS=python`` leaves them uncompiled.
"""

from __future__ import annotations

import logging
import math
import os
import threading

import numpy as np

from ..srbd import FEET0, N_LEGS, NB, NU, NX, P0, Q0, QUAT_BASIS_LEFT, ROT_C, SERIES_BELOW, V0, W0
from . import kernels_aot
from .sparse import MID_Q0, MID_W0, N_MID, NROWS_ACCURATE, R_Q_MID, R_W_MID

log = logging.getLogger(__name__)

_JITTED: list[str] = []  # the functions compiled by ``activate``, in definition order
_mode: str | None = None  # once activated: "aot", "jit" or "python" (uncompiled)
_activating = threading.Lock()

ENV = "QUADRUPED_GUI_KERNELS"
#: Room for one knot's entries, more than any kernel writes.  The widths of the scatter
#: plans come from the groups' declared blocks (``scatter_plan``); a kernel that writes
#: another number of entries per knot than its plan holds raises (its group's blocks
#: changed without it).
LOC_ENTRIES = 1024
_QBL = np.ascontiguousarray(QUAT_BASIS_LEFT)  # (4, 4, 4): L(e_a)


def _choice() -> str:
    return os.environ.get(ENV, "").strip().lower()


def mode() -> str | None:
    """How the kernels run once ``activate`` has run: "aot" (the ahead-of-time module), "jit"
    (numba, just in time) or "python" (uncompiled); None before."""
    return _mode


def needs_compiling() -> bool:
    """Whether loading the kernels will compile them ahead of time first (the first time
    after installing, about half a minute: the callers say so before they wait)."""
    return (_mode is None and _choice() not in ("python", "jit") and not kernels_aot.built()
            and not kernels_aot.failed())


def activate() -> None:
    """Compile the kernels once per process (see the module's text): by ``warm_up`` or by
    the first problem.  Thread-safe; a second call returns at once."""
    global _mode
    with _activating:
        if _mode is not None:
            return
        ns = globals()
        choice = _choice()
        if choice == "python":
            _mode = "python"
            return
        if choice != "jit":
            module = _ahead_of_time()
            if module is not None:
                for name in kernels_aot.SIGNATURES:
                    ns[name] = getattr(module, name)
                _mode = "aot"
                return
        plain = {name: ns[name] for name in _JITTED}
        try:
            import numba
            for name in _JITTED:  # helpers first, so that the kernels compile against jitted helpers
                ns[name] = numba.njit(cache=True, nogil=True)(ns[name])
            _exercise()
        except Exception:  # noqa: BLE001 - any failure of numba: the kernels run uncompiled
            log.warning("the compiled kernels are off: numba could not compile them; the solver runs them "
                        "uncompiled (slow)", exc_info=True)
            ns.update(plain)
            _mode = "python"
            return
        _mode = "jit"


def _ahead_of_time():
    """The ahead-of-time module, built now if it is not (None where it cannot be)."""
    try:
        module = kernels_aot.load()
        if module is None and kernels_aot.build():
            module = kernels_aot.load()
        return module
    except Exception:  # noqa: BLE001 - a module that does not load: just in time instead
        log.warning("the ahead-of-time kernels did not load; compiling them just in time", exc_info=True)
        return None


def scatter_plan(blocks: dict, inverse: np.ndarray, raw_offset: int, block_steps: dict | None = None) -> np.ndarray:
    """``pos`` (N, S): where entry ``c`` of knot ``k``'s local values goes in the
    assembled value array, for a group whose blocks (declared order, each N positions)
    start at ``raw_offset`` in the concatenated raw values (``Assembler.inverse``).

    ``block_steps`` maps the blocks declared at fewer positions (a leg's blocks at the
    steps where it pushes) to the indices (0 … N−1) of their positions; their columns
    hold −1 at the other knots, where the kernels leave the entries out."""
    block_steps = block_steps or {}
    full = {len(b.rows0) for name, b in blocks.items() if name not in block_steps}
    if len(full) != 1:
        raise ValueError("scatter plan: the blocks without block_steps differ in their number of positions")
    n = full.pop()
    cols, off = [], raw_offset
    for name, blk in blocks.items():
        n_pos, s = len(blk.rows0), len(blk.pi)
        where = inverse[off:off + n_pos * s].reshape(n_pos, s)
        if name in block_steps:
            steps = np.asarray(block_steps[name])
            if len(steps) != n_pos:
                raise ValueError(f"scatter plan: block {name!r} has {n_pos} positions, its steps {len(steps)}")
            padded = np.full((n, s), -1, dtype=np.int64)
            padded[steps] = where
            where = padded
        cols.append(where)
        off += n_pos * s
    return np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=np.int64)


def _jit(fn):
    """Mark ``fn`` for compilation by ``activate`` (until then it is plain Python)."""
    _JITTED.append(fn.__name__)
    return fn


# --------------------------------------------------------------------------------------
# Scalar helpers (inlined by numba).

@_jit
def _sinc_terms(th):
    t2 = th * th
    if th < SERIES_BELOW:
        return (1.0 - t2 / 6.0 + t2 * t2 / 120.0 - t2 ** 3 / 5040.0,
                -1.0 / 3.0 + t2 / 30.0 - t2 * t2 / 840.0,
                1.0 / 15.0 - t2 / 210.0 + t2 * t2 / 7560.0)
    sn, cs = math.sin(th), math.cos(th)
    return (sn / th, (th * cs - sn) / th ** 3, (3.0 * sn - 3.0 * th * cs - th * th * sn) / th ** 5)


@_jit
def _rot(q, r):
    """r (3, 3) = R(q), the quadratic form of srbd.quat_to_rot."""
    s, x, y, z = q[0], q[1], q[2], q[3]
    d = s * s - x * x - y * y - z * z
    r[0, 0] = d + 2.0 * x * x
    r[0, 1] = 2.0 * x * y - 2.0 * s * z
    r[0, 2] = 2.0 * x * z + 2.0 * s * y
    r[1, 0] = 2.0 * y * x + 2.0 * s * z
    r[1, 1] = d + 2.0 * y * y
    r[1, 2] = 2.0 * y * z - 2.0 * s * x
    r[2, 0] = 2.0 * z * x - 2.0 * s * y
    r[2, 1] = 2.0 * z * y + 2.0 * s * x
    r[2, 2] = d + 2.0 * z * z


@_jit
def _quat_left(q, out):
    """out (4, 4) = L(q), q ⊗ r = L(q) r."""
    s = q[0]
    out[0, 0] = s
    for i in range(3):
        out[0, 1 + i] = -q[1 + i]
        out[1 + i, 0] = q[1 + i]
        for j in range(3):
            out[1 + i, 1 + j] = s if i == j else 0.0
    out[1, 2] -= q[3]
    out[1, 3] += q[2]
    out[2, 1] += q[3]
    out[2, 3] -= q[1]
    out[3, 1] -= q[2]
    out[3, 2] += q[1]


@_jit
def _hat(v, out):
    out[0, 0] = 0.0
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 1] = 0.0
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    out[2, 2] = 0.0


@_jit
def _exp_step(w, dt, e, je):
    """e = exp(½ ω dt) (4,) and ∂e/∂ω (4, 3), as srbd.exp_step; returns (s, a, b)."""
    c = 0.5 * dt
    px, py, pz = c * w[0], c * w[1], c * w[2]
    th = math.sqrt(px * px + py * py + pz * pz)
    s, a, b = _sinc_terms(th)
    phi = (px, py, pz)
    e[0] = math.cos(th)
    for i in range(3):
        e[1 + i] = s * phi[i]
        je[0, i] = -c * s * phi[i]
        for j in range(3):
            je[1 + i, j] = c * ((s if i == j else 0.0) + a * phi[i] * phi[j])
    return s, a, b


@_jit
def _rot_t_dq(w, q, out, scale):
    """out (3, 4) = scale · ∂(R(q)ᵀ w)/∂q: [j, a] = 2 Σ_ib C_ijab w_i q_b."""
    for j in range(3):
        for a in range(4):
            acc = 0.0
            for i in range(3):
                for b in range(4):
                    acc += ROT_C[i, j, a, b] * w[i] * q[b]
            out[j, a] = 2.0 * scale * acc


@_jit
def _mm(a, b, scale, loc, c):
    """loc[c:] = scale · (a @ b) row by row, for a (r, 3) and b (3, 3); returns c + 3r."""
    for i in range(a.shape[0]):
        for j in range(3):
            loc[c] = scale * (a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j])
            c += 1
    return c


@_jit
def _leg_rel(x, leg, out):
    """out (3,) = p_leg − p of the state x (25,)."""
    for i in range(3):
        out[i] = x[FEET0 + 3 * leg + i] - x[P0 + i]


@_jit
def _force_axis(u, i):
    """Σ_legs f_leg[i] of the forces u (12,)."""
    acc = 0.0
    for leg in range(N_LEGS):
        acc += u[3 * leg + i]
    return acc


@_jit
def _force_sum(u, out):
    """out (3,) = Σ_i f_i of the forces u (12,)."""
    for i in range(3):
        out[i] = _force_axis(u, i)


@_jit
def _check_plan(pos, n):
    if pos.shape[0] < n or pos.shape[1] > LOC_ENTRIES:
        raise ValueError("scatter plan of the wrong shape")


@_jit
def _check_count(pos_k, c):
    """Before a kernel's first scatter: its entries per knot (the same at every knot) must be
    its plan's width."""
    if c != pos_k.shape[0]:
        raise ValueError("a kernel's entries per knot differ from its group's declared blocks")


@_jit
def _scatter(pos_k, loc, c, out):
    """Add one knot's local values loc[:c] at their places pos_k in out."""
    for j in range(c):
        out[pos_k[j]] += loc[j]


@_jit
def _torque_about(cx, cy, cz, x0, u, tau):
    """τ = Σ (p_i − c) × f_i about the point c = (cx, cy, cz), the feet of the state x0 (25,), forces u (12,)."""
    tau[0] = tau[1] = tau[2] = 0.0
    for leg in range(N_LEGS):
        rx = x0[FEET0 + 3 * leg] - cx
        ry = x0[FEET0 + 3 * leg + 1] - cy
        rz = x0[FEET0 + 3 * leg + 2] - cz
        fx, fy, fz = u[3 * leg], u[3 * leg + 1], u[3 * leg + 2]
        tau[0] += ry * fz - rz * fy
        tau[1] += rz * fx - rx * fz
        tau[2] += rx * fy - ry * fx


@_jit
def _rate(tau, q, w, inertia, inv, r, out):
    """out (3,) = I⁻¹(R(q)ᵀ τ − ω × Iω) (accurate.rate); r (3, 3) scratch."""
    _rot(q, r)
    tb0 = r[0, 0] * tau[0] + r[1, 0] * tau[1] + r[2, 0] * tau[2]
    tb1 = r[0, 1] * tau[0] + r[1, 1] * tau[1] + r[2, 1] * tau[2]
    tb2 = r[0, 2] * tau[0] + r[1, 2] * tau[1] + r[2, 2] * tau[2]
    iw0 = inertia[0, 0] * w[0] + inertia[0, 1] * w[1] + inertia[0, 2] * w[2]
    iw1 = inertia[1, 0] * w[0] + inertia[1, 1] * w[1] + inertia[1, 2] * w[2]
    iw2 = inertia[2, 0] * w[0] + inertia[2, 1] * w[1] + inertia[2, 2] * w[2]
    g0 = tb0 - (w[1] * iw2 - w[2] * iw1)
    g1 = tb1 - (w[2] * iw0 - w[0] * iw2)
    g2 = tb2 - (w[0] * iw1 - w[1] * iw0)
    for i in range(3):
        out[i] = inv[i, 0] * g0 + inv[i, 1] * g1 + inv[i, 2] * g2


@_jit
def _quat_mul(a, b, out):
    """out (4,) = a ⊗ b."""
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]


# --------------------------------------------------------------------------------------
# Euler dynamics (groups.Dynamics): 13 rows per interval.

@_jit
def dynamics_values(xs, us, dt, mass, gravity, inertia, inv, out):
    """Row values (N·13,) of ``Dynamics.values`` into ``out``."""
    n = us.shape[0]
    e = np.empty(4)
    je = np.empty((4, 3))
    qe = np.empty(4)
    r = np.empty((3, 3))
    tau = np.empty(3)
    wdot = np.empty(3)
    for k in range(n):
        x0, x1, u = xs[k], xs[k + 1], us[k]
        o = NB * k  # the rows are laid out as the body states
        for i in range(3):
            out[o + P0 + i] = x1[P0 + i] - x0[P0 + i] - dt * x0[V0 + i]
            acc = _force_axis(u, i) / mass
            if i == 2:
                acc -= gravity
            out[o + V0 + i] = x1[V0 + i] - x0[V0 + i] - dt * acc
        _exp_step(x0[W0:W0 + 3], dt, e, je)
        _quat_mul(x0[Q0:Q0 + 4], e, qe)
        for j in range(4):
            out[o + Q0 + j] = x1[Q0 + j] - qe[j]
        _torque_about(x0[P0], x0[P0 + 1], x0[P0 + 2], x0, u, tau)  # about the CoM
        _rate(tau, x0[Q0:Q0 + 4], x0[W0:W0 + 3], inertia, inv, r, wdot)
        for i in range(3):
            out[o + W0 + i] = x1[W0 + i] - x0[W0 + i] - dt * wdot[i]


@_jit
def dynamics_jacobian(xs, us, dt, mass, inertia, inv, pos, out):
    """Add the Jacobian of ``Dynamics`` (its blocks in declared order) into ``out``."""
    _check_plan(pos, us.shape[0])
    n = us.shape[0]
    loc = np.empty(LOC_ENTRIES)
    e = np.empty(4)
    je = np.empty((4, 3))
    lq = np.empty((4, 4))
    r = np.empty((3, 3))
    m3 = np.empty((3, 3))   # I⁻¹ Rᵀ
    h = np.empty((3, 3))
    tmp = np.empty((3, 3))
    tau = np.empty(3)
    rel = np.empty(3)
    iw = np.empty(3)
    dq = np.empty((3, 4))
    sf = np.empty(3)
    for k in range(n):
        x0, u = xs[k], us[k]
        q, w = x0[Q0:Q0 + 4], x0[W0:W0 + 3]
        c = 0
        for val in (1.0, -1.0, -dt, 1.0, -1.0):           # p/p1 p/p0 p/v0 v/v1 v/v0 (diag 3)
            for i in range(3):
                loc[c] = val
                c += 1
        for i in range(3 * N_LEGS):                        # v/f0 … v/f3 (diag 3)
            loc[c] = -dt / mass
            c += 1
        for i in range(4):                                 # q/q1 (diag 4)
            loc[c] = 1.0
            c += 1
        _exp_step(w, dt, e, je)
        # q/q0 = −R̄(e): [[e0, −ev], [ev, e0 I − ê]]
        _quat_left(e, lq)
        for i in range(4):
            for j in range(4):
                v = lq[i, j]
                if i > 0 and j > 0 and i != j:
                    v = -v
                loc[c] = -v
                c += 1
        _quat_left(q, lq)                                  # q/w0 = −L(q) je
        for i in range(4):
            for j in range(3):
                loc[c] = -(lq[i, 0] * je[0, j] + lq[i, 1] * je[1, j] + lq[i, 2] * je[2, j] + lq[i, 3] * je[3, j])
                c += 1
        for i in range(3):                                 # w/w1 (diag 3)
            loc[c] = 1.0
            c += 1
        for i in range(3):
            iw[i] = inertia[i, 0] * w[0] + inertia[i, 1] * w[1] + inertia[i, 2] * w[2]
        # w/w0 = −I − dt I⁻¹ (hat(Iω) − hat(ω) I)
        _hat(iw, h)
        _hat(w, tmp)
        for i in range(3):
            for j in range(3):
                m3[i, j] = h[i, j] - (tmp[i, 0] * inertia[0, j] + tmp[i, 1] * inertia[1, j] + tmp[i, 2] * inertia[2, j])
        for i in range(3):
            for j in range(3):
                a = inv[i, 0] * m3[0, j] + inv[i, 1] * m3[1, j] + inv[i, 2] * m3[2, j]
                loc[c] = (-1.0 if i == j else 0.0) - dt * a
                c += 1
        _torque_about(x0[P0], x0[P0 + 1], x0[P0 + 2], x0, u, tau)                                # w/q0 = −dt I⁻¹ ∂(Rᵀτ)/∂q
        _rot_t_dq(tau, q, dq, 1.0)
        for i in range(3):
            for j in range(4):
                loc[c] = -dt * (inv[i, 0] * dq[0, j] + inv[i, 1] * dq[1, j] + inv[i, 2] * dq[2, j])
                c += 1
        _rot(q, r)
        for i in range(3):
            for j in range(3):
                m3[i, j] = inv[i, 0] * r[j, 0] + inv[i, 1] * r[j, 1] + inv[i, 2] * r[j, 2]
        # w/p0 = −dt I⁻¹Rᵀ Σ hat(f_i)
        _force_sum(u, sf)
        _hat(sf, h)
        c = _mm(m3, h, -dt, loc, c)
        for leg in range(N_LEGS):                               # w/foot_i = dt I⁻¹Rᵀ hat(f_i)
            _hat(u[3 * leg:3 * leg + 3], h)
            c = _mm(m3, h, dt, loc, c)
        for leg in range(N_LEGS):                               # w/f_i = −dt I⁻¹Rᵀ hat(p_i − p)
            _leg_rel(x0, leg, rel)
            _hat(rel, h)
            c = _mm(m3, h, -dt, loc, c)
        if k == 0:
            _check_count(pos[0], c)
        _scatter(pos[k], loc, c, out)




@_jit
def dynamics_hessian(xs, us, lam, dt, inertia, inv, pos, out):
    """Add ``Σ λ ∇²c`` of ``Dynamics`` (its Hessian blocks in declared order) into ``out``."""
    _check_plan(pos, us.shape[0])
    n = us.shape[0]
    loc = np.empty(LOC_ENTRIES)
    e = np.empty(4)
    je = np.empty((4, 3))
    lq = np.empty((4, 4))
    r = np.empty((3, 3))
    tau = np.empty(3)
    mu = np.empty(3)
    nu = np.empty(3)
    g = np.empty((4, 3))
    hq = np.empty((4, 4))
    h = np.empty((3, 3))
    mh = np.empty((3, 3))
    hww = np.empty((3, 3))
    rel = np.empty(3)
    wts = np.empty(4)
    sf = np.empty(3)
    for k in range(n):
        x0, u = xs[k], us[k]
        lk = lam[NB * k:NB * k + NB]
        q, w = x0[Q0:Q0 + 4], x0[W0:W0 + 3]
        for j in range(3):   # μ = −dt I⁻¹ λ_ω (as lam @ inv.T)
            mu[j] = -dt * (lk[W0] * inv[j, 0] + lk[W0 + 1] * inv[j, 1] + lk[W0 + 2] * inv[j, 2])
        _torque_about(x0[P0], x0[P0 + 1], x0[P0 + 2], x0, u, tau)
        for a in range(4):
            for b in range(4):
                acc = 0.0
                for i in range(3):
                    for j in range(3):
                        acc += tau[i] * mu[j] * ROT_C[i, j, a, b]
                hq[a, b] = 2.0 * acc
            for i in range(3):   # g[a, i] = 2 Σ_jb C_ijab μ_j q_b
                acc = 0.0
                for j in range(3):
                    for b in range(4):
                        acc += ROT_C[i, j, a, b] * mu[j] * q[b]
                g[a, i] = 2.0 * acc
        c = 0
        for a in range(4):                                 # q0q0 (lower)
            for b in range(a + 1):
                loc[c] = hq[a, b]
                c += 1
        _force_sum(u, sf)                                  # q0p0 = g Σ hat(f_i)
        _hat(sf, h)
        c = _mm(g, h, 1.0, loc, c)
        for leg in range(N_LEGS):                               # q0foot_i = −g hat(f_i)
            _hat(u[3 * leg:3 * leg + 3], h)
            c = _mm(g, h, -1.0, loc, c)
        for leg in range(N_LEGS):                               # q0f_i = g hat(p_i − p)
            _leg_rel(x0, leg, rel)
            _hat(rel, h)
            c = _mm(g, h, 1.0, loc, c)
        _rot(q, r)                                         # ν = R μ
        for i in range(3):
            nu[i] = r[i, 0] * mu[0] + r[i, 1] * mu[1] + r[i, 2] * mu[2]
        _hat(nu, h)
        for leg in range(N_LEGS):                               # foot_i f_i = −hat(ν)
            for i in range(3):
                for j in range(3):
                    loc[c] = -h[i, j]
                    c += 1
        for leg in range(N_LEGS):                               # p0 f_i = hat(ν)
            for i in range(3):
                for j in range(3):
                    loc[c] = h[i, j]
                    c += 1
        # w0w0 = hat(μ) I − I hat(μ) − Σ_j wts_j ∂²e_j/∂ω², wts = L(q)ᵀ λ_q
        _hat(mu, mh)
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for l in range(3):
                    acc += mh[i, l] * inertia[l, j] - inertia[i, l] * mh[l, j]
                hww[i, j] = acc
        _quat_left(q, lq)
        for i in range(4):
            wts[i] = lq[0, i] * lk[Q0] + lq[1, i] * lk[Q0 + 1] + lq[2, i] * lk[Q0 + 2] + lq[3, i] * lk[Q0 + 3]
        s, a_, b_ = _exp_step(w, dt, e, je)
        cc = 0.5 * dt
        phi0, phi1, phi2 = cc * w[0], cc * w[1], cc * w[2]
        phi = (phi0, phi1, phi2)
        wphi = wts[1] * phi0 + wts[2] * phi1 + wts[3] * phi2
        for i in range(3):
            for j in range(3):
                pp = phi[i] * phi[j]
                eye = 1.0 if i == j else 0.0
                hv = (wts[0] * (-s * eye - a_ * pp)
                      + a_ * (wts[1 + i] * phi[j] + phi[i] * wts[1 + j] + wphi * eye) + b_ * wphi * pp)
                hww[i, j] -= cc * cc * hv
        for i in range(3):
            for j in range(i + 1):
                loc[c] = hww[i, j]
                c += 1
        for a in range(4):                                 # q0w0[a, l] = −Σ_ji L(e_a)[j, i] λ_q,j je[i, l]
            for i in range(4):
                wts[i] = (_QBL[a, 0, i] * lk[Q0] + _QBL[a, 1, i] * lk[Q0 + 1]
                          + _QBL[a, 2, i] * lk[Q0 + 2] + _QBL[a, 3, i] * lk[Q0 + 3])
            for l in range(3):
                loc[c] = -(wts[0] * je[0, l] + wts[1] * je[1, l] + wts[2] * je[2, l] + wts[3] * je[3, l])
                c += 1
        if k == 0:
            _check_count(pos[0], c)
        _scatter(pos[k], loc, c, out)





# --------------------------------------------------------------------------------------
# The accurate transcription's dynamics (accurate.AccurateDynamics): 20 rows per
# interval, three evaluation points s = 0, m, 1 of the rate g (see accurate.py).  Its
# per-leg blocks are declared only for the steps where the leg pushes: their plan
# columns hold −1 at the other steps (``scatter_plan``'s ``block_steps``), and the
# kernels compute those entries and leave them out (``_scatter_present``).

@_jit
def _acc_weights(h):
    """The steps' weights of the rate at s = 0, m, 1: α (Simpson, the ω rows), β (the ω_m
    rows), the torque centres' times c, and ψ_m's weights of ω_0, ω_m, ω_1."""
    return ((h / 6.0, 4.0 * h / 6.0, h / 6.0), (h / 8.0, 0.0, -h / 8.0), (0.0, 0.5 * h, h),
            (5.0 / 24.0, 8.0 / 24.0, -1.0 / 24.0))


@_jit
def _acc_points(x0, x1, y, h, gravity, pos, qs, ws):
    """The three points' torque centres pos (3, 3) = p_k + c_s v_k + d_s g⃗, quaternions
    qs (3, 4) and body rates ws (3, 3), rows s = 0, m, 1."""
    for a in range(3):
        cs = 0.5 * h * a                       # 0, h/2, h
        ds = (0.0, h * h / 8.0, h * h / 2.0)[a]
        for i in range(3):
            pos[a, i] = x0[P0 + i] + cs * x0[V0 + i]
        pos[a, 2] -= ds * gravity
    for j in range(4):
        qs[0, j] = x0[Q0 + j]
        qs[1, j] = y[MID_Q0 + j]
        qs[2, j] = x1[Q0 + j]
    for i in range(3):
        ws[0, i] = x0[W0 + i]
        ws[1, i] = y[MID_W0 + i]
        ws[2, i] = x1[W0 + i]


@_jit
def _psi(ws, h, psi1, psim):
    """ψ_1 = (ω_0 + 4 ω_m + ω_1)/6 + h/24 ω_0 × ω_1 and ψ_m = (5 ω_0 + 8 ω_m − ω_1)/24."""
    w0, wm, w1 = ws[0], ws[1], ws[2]
    cr0 = w0[1] * w1[2] - w0[2] * w1[1]
    cr1 = w0[2] * w1[0] - w0[0] * w1[2]
    cr2 = w0[0] * w1[1] - w0[1] * w1[0]
    cr = (cr0, cr1, cr2)
    for i in range(3):
        psi1[i] = (w0[i] + 4.0 * wm[i] + w1[i]) / 6.0 + (h / 24.0) * cr[i]
        psim[i] = (5.0 * w0[i] + 8.0 * wm[i] - w1[i]) / 24.0


@_jit
def _psi1_jac(ws, h, j1):
    """j1 (3, 3, 3): ∂ψ_1/∂ω_s by point s (ψ_m's are (5, 8, −1)/24 · I)."""
    _hat(ws[2], j1[0])
    _hat(ws[0], j1[2])
    for i in range(3):
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            j1[0, i, j] = eye / 6.0 - (h / 24.0) * j1[0, i, j]
            j1[1, i, j] = 4.0 / 6.0 * eye
            j1[2, i, j] = eye / 6.0 + (h / 24.0) * j1[2, i, j]


@_jit
def _minus_quat_right(e, lq, loc, c):
    """loc[c:] = −R̄(e) (4, 4) row by row (q ⊗ e = R̄(e) q); lq (4, 4) scratch; returns c + 16."""
    _quat_left(e, lq)
    for i in range(4):
        for j in range(4):
            v = lq[i, j]
            if i > 0 and j > 0 and i != j:
                v = -v
            loc[c] = -v
            c += 1
    return c


@_jit
def _exp_step_hess(w, dt, wts, out):
    """out (3, 3) = Σ_j wts_j ∂²e_j/∂ω² for e = exp(½ ω dt) (srbd.exp_step_hessian)."""
    cc = 0.5 * dt
    phi0, phi1, phi2 = cc * w[0], cc * w[1], cc * w[2]
    s, a_, b_ = _sinc_terms(math.sqrt(phi0 * phi0 + phi1 * phi1 + phi2 * phi2))
    phi = (phi0, phi1, phi2)
    wphi = wts[1] * phi0 + wts[2] * phi1 + wts[3] * phi2
    for i in range(3):
        for j in range(3):
            pp = phi[i] * phi[j]
            eye = 1.0 if i == j else 0.0
            hv = (wts[0] * (-s * eye - a_ * pp)
                  + a_ * (wts[1 + i] * phi[j] + phi[i] * wts[1 + j] + wphi * eye) + b_ * wphi * pp)
            out[i, j] = cc * cc * hv


@_jit
def _scatter_present(pos_k, loc, c, out):
    """``_scatter``, leaving out the entries whose place is −1 (blocks not declared at this knot)."""
    for j in range(c):
        p = pos_k[j]
        if p >= 0:
            out[p] += loc[j]


@_jit
def accurate_values(xs, us, ys, dt, mass, gravity, inertia, inv, out):
    """Row values (N·20,) of ``AccurateDynamics.values`` into ``out``."""
    n = us.shape[0]
    h = dt
    pos = np.empty((3, 3))
    qs = np.empty((3, 4))
    ws = np.empty((3, 3))
    r = np.empty((3, 3))
    tau = np.empty(3)
    g = np.empty(3)
    ga = np.empty(3)
    gb = np.empty(3)
    psi1 = np.empty(3)
    psim = np.empty(3)
    e = np.empty(4)
    je = np.empty((4, 3))
    qe = np.empty(4)
    alpha, beta, _, _ = _acc_weights(h)
    for k in range(n):
        x0, x1, u, y = xs[k], xs[k + 1], us[k], ys[k]
        o = NROWS_ACCURATE * k  # rows p, v, q, ω as the body states, then ω_m, q_m
        _acc_points(x0, x1, y, h, gravity, pos, qs, ws)
        for i in range(3):
            acc = _force_axis(u, i) / mass
            if i == 2:
                acc -= gravity
            out[o + P0 + i] = x1[P0 + i] - x0[P0 + i] - h * x0[V0 + i] - 0.5 * h * h * acc
            out[o + V0 + i] = x1[V0 + i] - x0[V0 + i] - h * acc
        _psi(ws, h, psi1, psim)
        _exp_step(psi1, h, e, je)
        _quat_mul(x0[Q0:Q0 + 4], e, qe)
        for j in range(4):
            out[o + Q0 + j] = x1[Q0 + j] - qe[j]
        for i in range(3):
            ga[i] = 0.0
            gb[i] = 0.0
        for a in range(3):
            _torque_about(pos[a, 0], pos[a, 1], pos[a, 2], x0, u, tau)
            _rate(tau, qs[a], ws[a], inertia, inv, r, g)
            for i in range(3):
                ga[i] += alpha[a] * g[i]
                gb[i] += beta[a] * g[i]
        for i in range(3):
            out[o + W0 + i] = ws[2, i] - ws[0, i] - ga[i]
            out[o + R_W_MID + i] = ws[1, i] - 0.5 * (ws[0, i] + ws[2, i]) - gb[i]
        _exp_step(psim, h, e, je)
        _quat_mul(x0[Q0:Q0 + 4], e, qe)
        for j in range(4):
            out[o + R_Q_MID + j] = y[MID_Q0 + j] - qe[j]


@_jit
def accurate_jacobian(xs, us, ys, dt, mass, gravity, inertia, inv, pos_plan, out):
    """Add the Jacobian of ``AccurateDynamics`` (its blocks in declared order, each
    per-leg block at every step, left out where its plan entry is −1) into ``out``."""
    n = us.shape[0]
    _check_plan(pos_plan, n)
    h = dt
    alpha, beta, cpt, jm = _acc_weights(h)
    loc = np.empty(LOC_ENTRIES)
    pos = np.empty((3, 3))
    qs = np.empty((3, 4))
    ws = np.empty((3, 3))
    psi1 = np.empty(3)
    psim = np.empty(3)
    e = np.empty(4)
    je = np.empty((4, 3))
    lq = np.empty((4, 4))
    scratch = np.empty((4, 4))
    lje = np.empty((4, 3))
    j1 = np.empty((3, 3, 3))
    r = np.empty((3, 3))
    ms = np.empty((3, 3, 3))      # I⁻¹ R(q_s)ᵀ by point
    gw = np.empty((3, 3, 3))      # ∂g_s/∂ω_s
    gq = np.empty((3, 3, 4))      # ∂g_s/∂q_s
    h3 = np.empty((3, 3))
    tmp = np.empty((3, 3))
    ma = np.empty((3, 3))
    mb = np.empty((3, 3))
    ta = np.empty((3, 3))
    tb = np.empty((3, 3))
    tau = np.empty(3)
    iw = np.empty(3)
    dq = np.empty((3, 4))
    rel = np.empty(3)
    sf = np.empty(3)
    for k in range(n):
        x0, x1, u, y = xs[k], xs[k + 1], us[k], ys[k]
        _acc_points(x0, x1, y, h, gravity, pos, qs, ws)
        c = 0
        for val in (1.0, -1.0, -h):                        # p/p1 p/p0 p/v0 (diag 3)
            for i in range(3):
                loc[c] = val
                c += 1
        for i in range(3 * N_LEGS):                        # p/f0 … p/f3 (diag 3)
            loc[c] = -0.5 * h * h / mass
            c += 1
        for val in (1.0, -1.0):                            # v/v1 v/v0 (diag 3)
            for i in range(3):
                loc[c] = val
                c += 1
        for i in range(3 * N_LEGS):                        # v/f0 … v/f3 (diag 3)
            loc[c] = -h / mass
            c += 1
        for i in range(4):                                 # q/q1 (diag 4)
            loc[c] = 1.0
            c += 1
        _psi(ws, h, psi1, psim)
        _psi1_jac(ws, h, j1)
        _exp_step(psi1, h, e, je)
        c = _minus_quat_right(e, scratch, loc, c)          # q/q0 = −R̄(e_1)
        _quat_left(qs[0], lq)
        for i in range(4):                                 # L(q_k) ∂e_1/∂ψ_1
            for j in range(3):
                lje[i, j] = lq[i, 0] * je[0, j] + lq[i, 1] * je[1, j] + lq[i, 2] * je[2, j] + lq[i, 3] * je[3, j]
        for a in range(3):                                 # q/w_s = −L(q_k) je_1 ∂ψ_1/∂ω_s
            for i in range(4):
                for j in range(3):
                    loc[c] = -(lje[i, 0] * j1[a, 0, j] + lje[i, 1] * j1[a, 1, j] + lje[i, 2] * j1[a, 2, j])
                    c += 1
        for i in range(4):                                 # qm/qm (diag 4)
            loc[c] = 1.0
            c += 1
        _exp_step(psim, h, e, je)
        c = _minus_quat_right(e, scratch, loc, c)          # qm/q0 = −R̄(e_m)
        for i in range(4):
            for j in range(3):
                lje[i, j] = lq[i, 0] * je[0, j] + lq[i, 1] * je[1, j] + lq[i, 2] * je[2, j] + lq[i, 3] * je[3, j]
        for a in range(3):                                 # qm/w_s = −jm_s L(q_k) je_m
            for i in range(4):
                for j in range(3):
                    loc[c] = -jm[a] * lje[i, j]
                    c += 1
        # the rate at each point: ∂g_s/∂ω_s = I⁻¹(hat(Iω) − hat(ω) I), ∂g_s/∂q_s = I⁻¹ ∂(Rᵀτ_s)/∂q
        for a in range(3):
            w = ws[a]
            for i in range(3):
                iw[i] = inertia[i, 0] * w[0] + inertia[i, 1] * w[1] + inertia[i, 2] * w[2]
            _hat(iw, h3)
            _hat(w, tmp)
            for i in range(3):
                for j in range(3):
                    ma[i, j] = h3[i, j] - (tmp[i, 0] * inertia[0, j] + tmp[i, 1] * inertia[1, j]
                                           + tmp[i, 2] * inertia[2, j])
            for i in range(3):
                for j in range(3):
                    gw[a, i, j] = inv[i, 0] * ma[0, j] + inv[i, 1] * ma[1, j] + inv[i, 2] * ma[2, j]
            _torque_about(pos[a, 0], pos[a, 1], pos[a, 2], x0, u, tau)
            _rot_t_dq(tau, qs[a], dq, 1.0)
            for i in range(3):
                for j in range(4):
                    gq[a, i, j] = inv[i, 0] * dq[0, j] + inv[i, 1] * dq[1, j] + inv[i, 2] * dq[2, j]
            _rot(qs[a], r)
            for i in range(3):
                for j in range(3):
                    ms[a, i, j] = inv[i, 0] * r[j, 0] + inv[i, 1] * r[j, 1] + inv[i, 2] * r[j, 2]
        for a in range(3):                                 # w/w_s: rate terms + identities
            top = (-1.0, 0.0, 1.0)[a]
            bottom = (-0.5, 1.0, -0.5)[a]
            for i in range(3):
                for j in range(3):
                    loc[c] = -alpha[a] * gw[a, i, j] + (top if i == j else 0.0)
                    c += 1
            for i in range(3):
                for j in range(3):
                    loc[c] = -beta[a] * gw[a, i, j] + (bottom if i == j else 0.0)
                    c += 1
        for a in range(3):                                 # w/q_s
            for scale in (alpha[a], beta[a]):
                for i in range(3):
                    for j in range(4):
                        loc[c] = -scale * gq[a, i, j]
                        c += 1
        _force_sum(u, sf)                                  # w/p0, w/v0 = −Σ_s (α_s, β_s)(1, c_s) M_s hat(F)
        _hat(sf, h3)
        for weight_c in (False, True):
            for i in range(3):
                for j in range(3):
                    acc_a = 0.0
                    acc_b = 0.0
                    for a in range(3):
                        wc = cpt[a] if weight_c else 1.0
                        acc_a += alpha[a] * wc * ms[a, i, j]
                        acc_b += beta[a] * wc * ms[a, i, j]
                    ma[i, j] = acc_a
                    mb[i, j] = acc_b
            c = _mm(ma, h3, -1.0, loc, c)
            c = _mm(mb, h3, -1.0, loc, c)
        for i in range(3):                                 # Σ_s α_s M_s, Σ_s β_s M_s
            for j in range(3):
                ma[i, j] = alpha[0] * ms[0, i, j] + alpha[1] * ms[1, i, j] + alpha[2] * ms[2, i, j]
                mb[i, j] = beta[0] * ms[0, i, j] + beta[1] * ms[1, i, j] + beta[2] * ms[2, i, j]
        for leg in range(N_LEGS):                               # w/foot_i = Σ_s (α_s, β_s) M_s hat(f_i)
            _hat(u[3 * leg:3 * leg + 3], h3)
            c = _mm(ma, h3, 1.0, loc, c)
            c = _mm(mb, h3, 1.0, loc, c)
        for leg in range(N_LEGS):                               # w/f_i = −Σ_s (α_s, β_s) M_s hat(p_i − pos_s)
            for i in range(3):
                for j in range(3):
                    ta[i, j] = 0.0
                    tb[i, j] = 0.0
            for a in range(3):
                for i in range(3):
                    rel[i] = x0[FEET0 + 3 * leg + i] - pos[a, i]
                _hat(rel, h3)
                for i in range(3):
                    for j in range(3):
                        v = ms[a, i, 0] * h3[0, j] + ms[a, i, 1] * h3[1, j] + ms[a, i, 2] * h3[2, j]
                        ta[i, j] += alpha[a] * v
                        tb[i, j] += beta[a] * v
            for i in range(3):
                for j in range(3):
                    loc[c] = -ta[i, j]
                    c += 1
            for i in range(3):
                for j in range(3):
                    loc[c] = -tb[i, j]
                    c += 1
        if k == 0:
            _check_count(pos_plan[0], c)
        _scatter_present(pos_plan[k], loc, c, out)


@_jit
def accurate_hessian(xs, us, ys, lam, dt, gravity, inertia, inv, pos_plan, out):
    """Add ``Σ λ ∇²c`` of ``AccurateDynamics`` (its Hessian blocks in declared order,
    left out where the plan entry is −1) into ``out``."""
    n = us.shape[0]
    _check_plan(pos_plan, n)
    h = dt
    alpha, beta, cpt, jm = _acc_weights(h)
    loc = np.empty(LOC_ENTRIES)
    pos = np.empty((3, 3))
    qs = np.empty((3, 4))
    ws = np.empty((3, 3))
    psi1 = np.empty(3)
    psim = np.empty(3)
    e = np.empty(4)
    je = np.empty((4, 3))
    lq = np.empty((4, 4))
    j1 = np.empty((3, 3, 3))
    r = np.empty((3, 3))
    tau = np.empty(3)
    mu = np.empty(3)
    nu = np.empty(3)
    g = np.empty((4, 3))
    h3 = np.empty((3, 3))
    mh = np.empty((3, 3))
    nsum = np.empty((3, 3))      # Σ_s hat(ν_s)
    ncsum = np.empty((3, 3))     # Σ_s c_s hat(ν_s)
    rel = np.empty(3)
    sf = np.empty(3)
    wts = np.empty(4)
    bl = np.empty(4)
    hpsi = np.empty((3, 3))
    tmp = np.empty((3, 3))
    hqp = np.empty((4, 3))
    ww = np.empty((3, 3, 3, 3))  # [s, t] (t ≤ s): the ω_s–ω_t blocks
    qw = np.empty((3, 4, 3))     # q_k–ω_s
    for k in range(n):
        x0, x1, u, y = xs[k], xs[k + 1], us[k], ys[k]
        lk = lam[NROWS_ACCURATE * k:NROWS_ACCURATE * (k + 1)]
        _acc_points(x0, x1, y, h, gravity, pos, qs, ws)
        _force_sum(u, sf)
        for i in range(3):
            for j in range(3):
                nsum[i, j] = 0.0
                ncsum[i, j] = 0.0
        for s in range(3):
            for t in range(3):
                for i in range(3):
                    for j in range(3):
                        ww[s, t, i, j] = 0.0
        c = 0
        # rate terms: λ of g_s is −(α_s λ_ω + β_s λ_m), μ_s = I⁻¹ that
        for a in range(3):
            q = qs[a]
            for j in range(3):
                mu[j] = 0.0
                for l in range(3):
                    mu[j] -= (alpha[a] * lk[W0 + l] + beta[a] * lk[R_W_MID + l]) * inv[j, l]
            _torque_about(pos[a, 0], pos[a, 1], pos[a, 2], x0, u, tau)
            for i_a in range(4):                           # q_s q_s (lower)
                for b in range(i_a + 1):
                    acc = 0.0
                    for i in range(3):
                        for j in range(3):
                            acc += tau[i] * mu[j] * ROT_C[i, j, i_a, b]
                    loc[c] = 2.0 * acc
                    c += 1
            for i_a in range(4):                           # g[a, i] = 2 Σ_jb C_ijab μ_j q_b
                for i in range(3):
                    acc = 0.0
                    for j in range(3):
                        for b in range(4):
                            acc += ROT_C[i, j, i_a, b] * mu[j] * q[b]
                    g[i_a, i] = 2.0 * acc
            _hat(sf, h3)
            c = _mm(g, h3, 1.0, loc, c)                    # q_s p0 = g hat(F)
            if a > 0:
                c = _mm(g, h3, cpt[a], loc, c)             # q_s v0 = c_s g hat(F)
            for leg in range(N_LEGS):
                _hat(u[3 * leg:3 * leg + 3], h3)           # q_s foot_i = −g hat(f_i)
                c = _mm(g, h3, -1.0, loc, c)
                for i in range(3):                         # q_s f_i = g hat(p_i − pos_s)
                    rel[i] = x0[FEET0 + 3 * leg + i] - pos[a, i]
                _hat(rel, h3)
                c = _mm(g, h3, 1.0, loc, c)
            _rot(q, r)                                     # ν_s = R(q_s) μ_s
            for i in range(3):
                nu[i] = r[i, 0] * mu[0] + r[i, 1] * mu[1] + r[i, 2] * mu[2]
            _hat(nu, h3)
            for i in range(3):
                for j in range(3):
                    nsum[i, j] += h3[i, j]
                    ncsum[i, j] += cpt[a] * h3[i, j]
            _hat(mu, mh)                                   # ω_s ω_s: hat(μ) I − I hat(μ)
            for i in range(3):
                for j in range(3):
                    acc = 0.0
                    for l in range(3):
                        acc += mh[i, l] * inertia[l, j] - inertia[i, l] * mh[l, j]
                    ww[a, a, i, j] += acc
        for leg in range(N_LEGS):                               # foot_i f_i, p0 f_i, v0 f_i
            for i in range(3):
                for j in range(3):
                    loc[c] = -nsum[i, j]
                    c += 1
            for i in range(3):
                for j in range(3):
                    loc[c] = nsum[i, j]
                    c += 1
            for i in range(3):
                for j in range(3):
                    loc[c] = ncsum[i, j]
                    c += 1
        # the quaternion steps: −λᵀ (q_k ⊗ exp(½ h ψ(ω))), ψ_1 then ψ_m
        _psi(ws, h, psi1, psim)
        _psi1_jac(ws, h, j1)
        _quat_left(qs[0], lq)
        for step in range(2):
            o = Q0 if step == 0 else R_Q_MID
            psi = psi1 if step == 0 else psim
            _exp_step(psi, h, e, je)
            for i in range(4):                             # L(q_k)ᵀ λ
                wts[i] = lq[0, i] * lk[o] + lq[1, i] * lk[o + 1] + lq[2, i] * lk[o + 2] + lq[3, i] * lk[o + 3]
            _exp_step_hess(psi, h, wts, hpsi)
            for i_a in range(4):                           # ∂²/∂q_k∂ψ[a, l] = −Σ_ji L(e_a)[j, i] λ_j je[i, l]
                for i in range(4):
                    bl[i] = (_QBL[i_a, 0, i] * lk[o] + _QBL[i_a, 1, i] * lk[o + 1]
                             + _QBL[i_a, 2, i] * lk[o + 2] + _QBL[i_a, 3, i] * lk[o + 3])
                for l in range(3):
                    hqp[i_a, l] = -(bl[0] * je[0, l] + bl[1] * je[1, l] + bl[2] * je[2, l] + bl[3] * je[3, l])
            for s in range(3):
                for i_a in range(4):
                    for l in range(3):
                        if step == 0:
                            v = hqp[i_a, 0] * j1[s, 0, l] + hqp[i_a, 1] * j1[s, 1, l] + hqp[i_a, 2] * j1[s, 2, l]
                        else:
                            v = jm[s] * hqp[i_a, l]
                        if step == 0:
                            qw[s, i_a, l] = v
                        else:
                            qw[s, i_a, l] += v
                for t in range(s + 1):                     # ω_s ω_t −= J_sᵀ H_ψ J_t
                    if step == 0:
                        for i in range(3):
                            for j in range(3):
                                tmp[i, j] = hpsi[i, 0] * j1[t, 0, j] + hpsi[i, 1] * j1[t, 1, j] + hpsi[i, 2] * j1[t, 2, j]
                        for i in range(3):
                            for j in range(3):
                                ww[s, t, i, j] -= j1[s, 0, i] * tmp[0, j] + j1[s, 1, i] * tmp[1, j] + j1[s, 2, i] * tmp[2, j]
                    else:
                        for i in range(3):
                            for j in range(3):
                                ww[s, t, i, j] -= jm[s] * jm[t] * hpsi[i, j]
            if step == 0:                                  # the commutator h/24 ω_k × ω_{k+1} of ψ_1
                for i in range(3):
                    rel[i] = je[0, i] * wts[0] + je[1, i] * wts[1] + je[2, i] * wts[2] + je[3, i] * wts[3]
                _hat(rel, h3)
                for i in range(3):
                    for j in range(3):
                        ww[2, 0, i, j] -= (h / 24.0) * h3[i, j]
        for s in range(3):                                 # ω_s ω_t (t ≤ s; lower for t = s), q_k ω_s
            for t in range(s + 1):
                for i in range(3):
                    for j in range(3 if t < s else i + 1):
                        loc[c] = ww[s, t, i, j]
                        c += 1
            for i_a in range(4):
                for l in range(3):
                    loc[c] = qw[s, i_a, l]
                    c += 1
        if k == 0:
            _check_count(pos_plan[0], c)
        _scatter_present(pos_plan[k], loc, c, out)


# --------------------------------------------------------------------------------------
# Foot boxes (groups.Kinematics): 12 rows per knot, Rᵀ (p_i − p).

@_jit
def kinematics_values(xs, out):
    r = np.empty((3, 3))
    for k in range(xs.shape[0]):
        x = xs[k]
        _rot(x[Q0:Q0 + 4], r)
        for leg in range(N_LEGS):
            r0 = x[FEET0 + 3 * leg] - x[P0]
            r1 = x[FEET0 + 3 * leg + 1] - x[P0 + 1]
            r2 = x[FEET0 + 3 * leg + 2] - x[P0 + 2]
            for i in range(3):
                out[3 * N_LEGS * k + 3 * leg + i] = r[0, i] * r0 + r[1, i] * r1 + r[2, i] * r2


@_jit
def kinematics_jacobian(xs, pos, out):
    _check_plan(pos, xs.shape[0])
    loc = np.empty(LOC_ENTRIES)
    r = np.empty((3, 3))
    rel = np.empty(3)
    dq = np.empty((3, 4))
    for k in range(xs.shape[0]):
        x = xs[k]
        q = x[Q0:Q0 + 4]
        _rot(q, r)
        c = 0
        for leg in range(N_LEGS):
            _leg_rel(x, leg, rel)
            _rot_t_dq(rel, q, dq, 1.0)                     # {leg}/q
            for i in range(3):
                for a in range(4):
                    loc[c] = dq[i, a]
                    c += 1
            for i in range(3):                             # {leg}/p = −Rᵀ
                for j in range(3):
                    loc[c] = -r[j, i]
                    c += 1
            for i in range(3):                             # {leg}/foot = Rᵀ
                for j in range(3):
                    loc[c] = r[j, i]
                    c += 1
        if k == 0:
            _check_count(pos[0], c)
        _scatter(pos[k], loc, c, out)


@_jit
def kinematics_hessian(xs, lam, pos, out):
    _check_plan(pos, xs.shape[0])
    loc = np.empty(LOC_ENTRIES)
    rel = np.empty(3)
    for k in range(xs.shape[0]):
        x = xs[k]
        q = x[Q0:Q0 + 4]
        c = 0
        for leg in range(N_LEGS):
            lk = lam[3 * (N_LEGS * k + leg):3 * (N_LEGS * k + leg) + 3]
            _leg_rel(x, leg, rel)
            for a in range(4):                             # {leg}/qq (lower): 2 Σ_ij rel_i λ_j C_ijab
                for b in range(a + 1):
                    acc = 0.0
                    for i in range(3):
                        for j in range(3):
                            acc += rel[i] * lk[j] * ROT_C[i, j, a, b]
                    loc[c] = 2.0 * acc
                    c += 1
            start = c                                      # {leg}/qfoot: 2 Σ_jb C_ijab λ_j q_b
            for a in range(4):
                for i in range(3):
                    acc = 0.0
                    for j in range(3):
                        for b in range(4):
                            acc += ROT_C[i, j, a, b] * lk[j] * q[b]
                    loc[c] = 2.0 * acc
                    c += 1
            for j in range(12):                            # {leg}/qp = −qfoot
                loc[c] = -loc[start + j]
                c += 1
        if k == 0:
            _check_count(pos[0], c)
        _scatter(pos[k], loc, c, out)


# --------------------------------------------------------------------------------------
# The terrain's edge terms (terrain_terms.TermSum) and the friction frame
# (terrain_groups.frame_from): per point, the numbers of their numpy definitions.

@_jit
def _step4(d, e, out, o):
    """The blended unit step and its three derivatives at ``d`` into ``out[o:o+4]``."""
    if e <= 0.0:
        out[o] = 1.0 if d >= 0.0 else 0.0
        out[o + 1] = out[o + 2] = out[o + 3] = 0.0
        return
    t = d / e + 0.5
    if t <= 0.0:
        out[o] = out[o + 1] = out[o + 2] = out[o + 3] = 0.0
        return
    if t >= 1.0:
        out[o] = 1.0
        out[o + 1] = out[o + 2] = out[o + 3] = 0.0
        return
    u = 1.0 - t
    out[o] = t * t * t * (t * (6.0 * t - 15.0) + 10.0)
    out[o + 1] = 30.0 * t * t * u * u / e
    out[o + 2] = 60.0 * t * u * (1.0 - 2.0 * t) / (e * e)
    out[o + 3] = 60.0 * (1.0 - 6.0 * t + 6.0 * t * t) / (e * e * e)


@_jit
def terms_evaluate(x, y, c, s, at, lo, hi, coef, kink, e_along, e_across, h, g, hess, third):
    """``TermSum.evaluate`` at points (N,) into h (N,), g (N, 2), hess (N, 2, 2) and third
    (N, 2, 2, 2) (third of length 0: not computed)."""
    want3 = third.shape[0] > 0
    buf = np.empty(12)
    for n in range(x.shape[0]):
        hv = gx = gy = hxx = hxy = hyy = 0.0
        txxx = txxy = txyy = tyyy = 0.0
        for j in range(c.shape[0]):
            cj, sj = c[j], s[j]
            b = y[n] * cj - x[n] * sj
            _step4(b - lo[j], e_across, buf, 4)
            _step4(b - hi[j], e_across, buf, 8)
            w0, w1, w2, w3 = buf[4] - buf[8], buf[5] - buf[9], buf[6] - buf[10], buf[7] - buf[11]
            if w0 == 0.0 and w1 == 0.0 and w2 == 0.0 and w3 == 0.0:
                continue
            a = x[n] * cj + y[n] * sj - at[j]
            _step4(a, e_along, buf, 0)
            if kink[j]:
                if e_along <= 0.0:
                    k0 = a if a > 0.0 else 0.0
                elif a >= 0.5 * e_along:
                    k0 = a
                else:
                    t = min(max(a / e_along + 0.5, 0.0), 1.0)
                    k0 = e_along * t ** 4 * (t * (t - 3.0) + 2.5)
                p0, p1, p2, p3 = k0, buf[0], buf[1], buf[2]
            else:
                p0, p1, p2, p3 = buf[0], buf[1], buf[2], buf[3]
            k = coef[j]
            hv += k * p0 * w0
            la, lb = k * p1 * w0, k * p0 * w1
            gx += cj * la - sj * lb
            gy += sj * la + cj * lb
            haa, hab, hbb = k * p2 * w0, k * p1 * w1, k * p0 * w2
            hxx += cj * cj * haa - 2.0 * cj * sj * hab + sj * sj * hbb
            hxy += cj * sj * haa + (cj * cj - sj * sj) * hab - cj * sj * hbb
            hyy += sj * sj * haa + 2.0 * cj * sj * hab + cj * cj * hbb
            if want3:
                q0, q1, q2, q3 = k * p3 * w0, k * p2 * w1, k * p1 * w2, k * p0 * w3
                c2, s2 = cj * cj, sj * sj
                txxx += c2 * cj * q0 - 3.0 * c2 * sj * q1 + 3.0 * cj * s2 * q2 - s2 * sj * q3
                txxy += c2 * sj * q0 + (c2 * cj - 2.0 * cj * s2) * q1 + (s2 * sj - 2.0 * c2 * sj) * q2 + cj * s2 * q3
                txyy += cj * s2 * q0 + (2.0 * c2 * sj - s2 * sj) * q1 + (c2 * cj - 2.0 * cj * s2) * q2 - c2 * sj * q3
                tyyy += s2 * sj * q0 + 3.0 * s2 * cj * q1 + 3.0 * sj * c2 * q2 + c2 * cj * q3
        h[n] = hv
        g[n, 0], g[n, 1] = gx, gy
        hess[n, 0, 0], hess[n, 0, 1], hess[n, 1, 0], hess[n, 1, 1] = hxx, hxy, hxy, hyy
        if want3:
            third[n, 0, 0, 0] = txxx
            third[n, 0, 0, 1] = third[n, 0, 1, 0] = third[n, 1, 0, 0] = txxy
            third[n, 0, 1, 1] = third[n, 1, 0, 1] = third[n, 1, 1, 0] = txyy
            third[n, 1, 1, 1] = tyyy


@_jit
def frame_from(g, hess, third, fr, d, d2):
    """``terrain_groups.frame_from``: [n, t1, t2] (N, 3, 3) with their first (N, 3, 3, 2) and
    second (N, 3, 3, 2, 2) derivatives from the height's derivatives."""
    m = np.zeros(3)
    dm = np.zeros((3, 2))
    d2m = np.zeros((3, 2, 2))
    for n in range(g.shape[0]):
        for v in range(3):
            m[:] = 0.0
            dm[:, :] = 0.0
            d2m[:, :, :] = 0.0
            if v == 0:
                m[0], m[1], m[2] = -g[n, 0], -g[n, 1], 1.0
                for i in range(2):
                    for a in range(2):
                        dm[i, a] = -hess[n, i, a]
                        for b in range(2):
                            d2m[i, a, b] = -third[n, i, a, b]
            else:
                i = v - 1
                m[i], m[2] = 1.0, g[n, i]
                for a in range(2):
                    dm[2, a] = hess[n, i, a]
                    for b in range(2):
                        d2m[2, a, b] = third[n, i, a, b]
            r = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
            r3 = r * r * r
            r5 = r3 * r * r
            aa = np.zeros(2)
            for a in range(2):
                aa[a] = m[0] * dm[0, a] + m[1] * dm[1, a] + m[2] * dm[2, a]
            for i in range(3):
                fr[n, v, i] = m[i] / r
                for a in range(2):
                    d[n, v, i, a] = dm[i, a] / r - m[i] * aa[a] / r3
            for a in range(2):
                for b in range(2):
                    bb = 0.0
                    for i in range(3):
                        bb += dm[i, a] * dm[i, b] + m[i] * d2m[i, a, b]
                    for i in range(3):
                        d2[n, v, i, a, b] = (d2m[i, a, b] / r - (dm[i, a] * aa[b] + dm[i, b] * aa[a]) / r3
                                             - m[i] * bb / r3 + 3.0 * m[i] * aa[a] * aa[b] / r5)


def _exercise() -> None:
    """Call every kernel once on a problem of no steps (compiles each, or loads it from
    numba's cache: the types are those of a real problem's arrays)."""
    xs, us, ys = np.zeros((1, NX)), np.zeros((0, NU)), np.zeros((0, N_MID))
    eye, lam, out = np.eye(3), np.zeros(0), np.zeros(0)
    plan = np.zeros((0, 0), np.int64)
    dynamics_values(xs, us, 0.05, 1.0, 9.81, eye, eye, out)
    dynamics_jacobian(xs, us, 0.05, 1.0, eye, eye, plan, out)
    dynamics_hessian(xs, us, lam, 0.05, eye, eye, plan, out)
    kinematics_values(xs[:0], out)
    kinematics_jacobian(xs[:0], plan, out)
    kinematics_hessian(xs[:0], lam, plan, out)
    accurate_values(xs, us, ys, 0.05, 1.0, 9.81, eye, eye, out)
    accurate_jacobian(xs, us, ys, 0.05, 1.0, 9.81, eye, eye, plan, out)
    accurate_hessian(xs, us, ys, lam, 0.05, 9.81, eye, eye, plan, out)


def warm_up() -> None:
    """Load the kernels now (``activate``), so that the first solve does not pay for them."""
    activate()
