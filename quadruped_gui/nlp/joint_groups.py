"""The robot's joints in the NLP: joint angles as variables, their legs' forward kinematics
and the joint torque limits (``solver.joint_limits``; docs/decisions/joint-limits.md).

With joint limits on, a scenario's model must have legs (``model.robot``).  The problem then
has 12 more variables per knot, the joint angles ``θ_k,i = (haa, hfe, kfe)`` of each leg
(``Layout.joint``), bounded by the joint's range less ``RANGE_MARGIN`` (and the knee kept on
its side, at least ``KNEE_MARGIN`` from straight), and two groups:

* ``LegKinematics`` (3 rows per knot and leg): the leg's forward kinematics reaches the
  state's foot, ``FK_i(θ_k,i) = R_kᵀ(p_i,k − p_k) + r_i e_z − h_i`` (the foot's centre ``r_i``
  above its contact point in the body frame, as ``robot.Leg.nominal_foot_from_hip``; ``h_i``
  the hip), written in the body frame, so the foot's reach from its hip and the joint
  ranges hold at every knot;
* ``JointTorque`` (3 rows per stance interval and leg): ``|τ| ≤ TORQUE_SHARE · τ_max`` with
  ``τ = J_i(θ_k,i)ᵀ(−R_kᵀ f_i,k)`` (``kinematics.joint_torques``).

The kinematics are ``model.kinematics``' (``foot_position``, ``foot_jacobian``); their
second and third derivatives, which the Jacobian of the torque rows and the Hessians need,
are worked out here from the same formula (``fk_derivatives``).  On the compiled path
(``kernels.use_for``) the two groups' kernels (``kernels.leg_kinematics_*``,
``kernels.joint_torque_*``) compute the same numbers knot by knot.
"""

from __future__ import annotations

import numpy as np

from .. import srbd
from ..errors import InputError
from ..srbd import FEET, FEET0, LEGS, N_LEGS, P, P0, Q, Q0, Model
from . import kernels
from .groups import Group
from .sparse import Block, Layout, take_blocks

#: joint angles per knot: (haa, hfe, kfe) for LF, LH, RF, RH
N_JOINT = 3 * N_LEGS
#: rad kept inside each end of a joint's range
RANGE_MARGIN = 0.01
#: rad a knee keeps from straight, on its own side (``robot.Leg.knee``)
KNEE_MARGIN = 0.1
#: the share of each motor's torque limit the plan may use
TORQUE_SHARE = 0.99


def legs_of(model: Model):
    """The model's legs in the order LF, LH, RF, RH, or ``InputError`` for a model without."""
    if getattr(model, "robot", None) is None:
        raise InputError("solver.joint_limits: the model has no legs (the seed's box robot); name a robot "
                         "with legs (model.robot, e.g. \"unitree_go2\") or turn joint limits off")
    return [model.robot.leg(name) for name in LEGS]


def joint_bounds(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (12,): the joint angle variables' bounds of one knot."""
    lo, hi = [], []
    for leg in legs_of(model):
        a = leg.lower + RANGE_MARGIN
        b = leg.upper - RANGE_MARGIN
        if leg.knee_sign < 0:
            b[2] = min(b[2], -KNEE_MARGIN)
        else:
            a[2] = max(a[2], KNEE_MARGIN)
        if np.any(a >= b):
            j = int(np.argmax(a >= b))
            raise InputError(f"model.legs.{leg.name}.joints: the range of {('haa', 'hfe', 'kfe')[j]} leaves no room "
                             f"inside its margins ({RANGE_MARGIN} rad, the knee {KNEE_MARGIN} rad from straight)")
        lo.append(a)
        hi.append(b)
    return np.concatenate(lo), np.concatenate(hi)


def hip_shift(model: Model) -> np.ndarray:
    """(4, 4) per leg: ``−h_i`` (body frame, m; what turns a foot's centre relative to the CoM
    into its centre relative to its hip) and the foot radius ``r_i`` (m).  The foot's centre
    is its contact point raised by ``r_i`` along the world's vertical (a sphere standing on
    level ground), as ``check``'s robot limits take it (docs/robots.md)."""
    legs = legs_of(model)
    return np.array([[-leg.hip[0], -leg.hip[1], -leg.hip[2], leg.foot_radius] for leg in legs])


def foot_targets(model: Model, xs: np.ndarray, shift: np.ndarray | None = None) -> np.ndarray:
    """(K, 4, 3) each foot's centre relative to its hip in the body frame, for states ``xs``."""
    shift = hip_shift(model) if shift is None else shift
    rel = xs[:, FEET].reshape(len(xs), N_LEGS, 3) - xs[:, None, P]
    rel[..., 2] += shift[:, 3]
    body = rel @ srbd.quat_to_rot(xs[:, Q])  # Rᵀ rel, leg by leg
    return body + shift[:, :3]


def joint_guess(model: Model, xs: np.ndarray) -> np.ndarray:
    """(K, 12) joint angles putting each leg's foot where the states ``xs`` have it
    (``kinematics.inverse_kinematics``; the nearest pose for a foot out of reach)."""
    from ..model.kinematics import inverse_kinematics
    targets = foot_targets(model, xs)
    return np.concatenate([inverse_kinematics(leg, targets[:, i]).q for i, leg in enumerate(legs_of(model))],
                          axis=1)


# --------------------------------------------------------------------------------------
# The leg's forward kinematics and its derivatives.

GEOMETRY_KEYS = ("l1", "l2", "ox", "oz", "vy")


def geometry(legs) -> dict:
    """The legs' numbers the kinematics take, each (len(legs),): thigh ``l1``, shank ``l2``,
    HFE offset ``ox``, ``oz`` and the leg plane's lateral offset ``vy`` (signed by side)."""
    return {"l1": np.array([g.thigh for g in legs], float), "l2": np.array([g.shank for g in legs], float),
            "ox": np.array([g.hfe_offset[0] for g in legs], float),
            "oz": np.array([g.hfe_offset[1] for g in legs], float),
            "vy": np.array([g.side * g.abduction_offset for g in legs], float)}


#: X = ∂Rx/∂θ1 · Rxᵀ, the turn about the base x axis: ∂ⁿ(Rx w)/∂θ1ⁿ = Xⁿ Rx w
_X = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _basis_of(n2: int, n3: int) -> tuple[int, float]:
    """Which of the base vectors ``[p, Rx u⊥, Rx b⊥, Rx u, Rx b]`` (``fk_derivatives``), and its
    sign, is ``∂^(n2+n3) p / ∂θ2^n2 ∂θ3^n3`` (before the θ1 derivatives): with ``u`` the leg
    plane's (x, z) of hip flexion to foot, ``b`` the shank's, ``(x, z)⊥ = (z, −x)`` and
    ``∂u/∂θ2 = u⊥``, ``∂u/∂θ3 = ∂b/∂θ2 = ∂b/∂θ3 = b⊥``, ``⊥⊥ = −1``."""
    m = n2 + n3
    if m == 0:
        return 0, 1.0
    odd = m % 2 == 1
    sign = 1.0 if m % 4 in (1, 0) else -1.0  # ⊥, −1, −⊥, 1
    return (1 if odd else 3) + (0 if n3 == 0 else 1), sign


def _derivative_map(order: int) -> np.ndarray:
    """(15, 3 + 9 + …) the constant map from the base vectors (3 × 5, row-major) to the
    entries of ``[p, J, H, T]`` up to ``order``, each level laid out row-major."""
    cols = []
    for level in range(order + 1):
        for a in range(3):
            for idx in np.ndindex(*(3,) * level):
                n = np.bincount(np.array(idx, dtype=int), minlength=3) if level else np.zeros(3, int)
                k, sign = _basis_of(int(n[1]), int(n[2]))
                xn = np.linalg.matrix_power(_X, int(n[0]))
                col = np.zeros((3, 5))
                col[:, k] = sign * xn[a]
                cols.append(col.ravel())
    return np.array(cols).T


_MAPS = [_derivative_map(order) for order in range(4)]
#: the map of each level alone: ``p`` (15, 3), ``J`` (15, 9), ``H`` (15, 27), ``T`` (15, 81)
_LEVEL_MAPS = [np.ascontiguousarray(_MAPS[level][:, sum(3 ** (j + 1) for j in range(level)):][:, :3 ** (level + 1)])
               for level in range(4)]


def kernel_maps() -> tuple[np.ndarray, np.ndarray]:
    """``_LEVEL_MAPS`` for the kernels: (idx, coef), each (4, 81), level n in the first 3^(n+1)
    columns: entry s of level n is ``coef[n, s] · base[idx[n, s]]`` (every column of the maps
    has at most one entry, ±1: a row of Xⁿ picks one component)."""
    idx, coef = np.zeros((4, 81), np.int64), np.zeros((4, 81))
    for n, m in enumerate(_LEVEL_MAPS):
        if np.any(np.count_nonzero(m, axis=0) > 1):  # pragma: no cover - the maps' construction
            raise AssertionError("a derivative map column with more than one entry")
        idx[n, :m.shape[1]] = np.argmax(np.abs(m), axis=0)
        coef[n, :m.shape[1]] = m[idx[n, :m.shape[1]], np.arange(m.shape[1])]
    return idx, coef


_KERNEL_MAPS = kernel_maps()


def _base(geom: dict, th: np.ndarray) -> np.ndarray:
    """(N, 15) the five base vectors of ``fk_derivatives`` (rows of ``(3, 5)``, Rx applied)."""
    shape = th.shape[:-1]
    l1, l2, ox, oz, vy = (np.asarray(geom[k], float) for k in GEOMETRY_KEYS)
    c1, s1 = np.cos(th[..., 0]), np.sin(th[..., 0])
    q23 = th[..., 1] + th[..., 2]
    bx, bz = -l2 * np.sin(q23), -l2 * np.cos(q23)
    ux, uz = bx - l1 * np.sin(th[..., 1]), bz - l1 * np.cos(th[..., 1])
    pz = oz + uz
    # the five vectors in the leg's abducted frame: P, u⊥, b⊥, u, b, as (x, y, z); then Rx
    base = np.empty(shape + (3, 5))
    base[..., 0, 0] = ox + ux
    base[..., 0, 1] = uz
    base[..., 0, 2] = bz
    base[..., 0, 3] = ux
    base[..., 0, 4] = bx
    az = np.stack([pz, -ux, -bx, uz, bz], axis=-1)
    base[..., 1, :] = -s1[..., None] * az
    base[..., 2, :] = c1[..., None] * az
    base[..., 1, 0] += c1 * vy
    base[..., 2, 0] += s1 * vy
    return base.reshape(-1, 15)


def fk_derivatives(geom: dict, th, order: int = 1) -> list[np.ndarray]:
    """The foot centre's position relative to the hip ``p(θ)`` (…, 3) for joint angles ``θ``
    (…, 3), base frame, and its derivatives up to ``order`` (≤ 3): ``[p, J, H, T]`` with
    ``J[…, a, b] = ∂p_a/∂θ_b``, ``H[…, a, b, c] = ∂²p_a/∂θ_b∂θ_c`` and ``T`` the third.
    ``geom``: ``geometry(legs)`` entries broadcastable to ``θ``'s leading shape (one leg's
    numbers, or the four legs' against (K, 4, 3) angles).

    From ``p = Rx(θ1)·(ox + ux, vy, oz + uz)`` (``kinematics.foot_position``): every derivative
    is ± Xⁿ (n θ1-derivatives) applied to one of five base vectors (``_basis_of``), so all of
    them are one constant linear map (``_MAPS``) of those."""
    th = np.asarray(th, dtype=float)
    shape = th.shape[:-1]
    flat = _base(geom, th) @ _MAPS[order]
    out, start = [], 0
    for level in range(order + 1):
        size = 3 ** (level + 1)
        out.append(flat[:, start:start + size].reshape(shape + (3,) * (level + 1)))
        start += size
    return out


class LegState:
    """The legs' kinematics at the current point, shared by the two groups and computed once
    per point (IPOPT asks for the rows, their Jacobian and the Hessian at the same point):
    ``level(js, n)`` the n-th derivative of every leg's foot position at every knot,
    (K, 4, 3, …), ``rot(xs)`` the body's rotations (K, 3, 3)."""

    def __init__(self, model: Model, K: int):
        self.geom = geometry(legs_of(model))
        #: (4, 5) the same numbers for the kernels, a row per leg
        self.geom_array = np.ascontiguousarray(np.stack([self.geom[k] for k in GEOMETRY_KEYS], axis=1))
        self.K = K
        self._js = None
        self._q = None

    def level(self, js: np.ndarray, n: int) -> np.ndarray:
        if self._js is None or not np.array_equal(js, self._js):
            self._js = np.array(js, dtype=float)
            self._base = _base(self.geom, self._js.reshape(self.K, N_LEGS, 3))
            self._levels = {}
        if n not in self._levels:
            self._levels[n] = (self._base @ _LEVEL_MAPS[n]).reshape((self.K, N_LEGS) + (3,) * (n + 1))
        return self._levels[n]

    def rot(self, xs: np.ndarray) -> np.ndarray:
        q = xs[:, Q]
        if self._q is None or not np.array_equal(q, self._q):
            self._q = np.array(q, dtype=float)
            self._rot = srbd.quat_to_rot(self._q)
        return self._rot


# --------------------------------------------------------------------------------------
# The groups.

class LegKinematics(Group):
    """``FK_i(θ_k,i) − r_i e_z + h_i − R_kᵀ(p_i,k − p_k) = 0`` for every knot k and leg i (rows
    knot by knot, leg by leg, x y z; the body frame, m): the leg's forward kinematics puts the
    foot's contact point where the state has it.  Written in the body frame (not the world
    frame, ``R_k(FK_i − r_i e_z + h_i) + p_k − p_i,k``), each row takes every component of the
    CoM and the foot (``Rᵀ`` blocks), so the three rows of a leg and knot are alike to MUMPS,
    which eliminates them as one (docs/decisions/joint-limits.md)."""

    name = "leg_kinematics"
    needs_joints = True
    has_kernels = True

    def __init__(self, lay: Layout, model: Model, state: LegState | None = None):
        super().__init__()
        self.K = K = lay.K
        self.state = LegState(model, K) if state is None else state
        self.shift = np.ascontiguousarray(hip_shift(model))
        self.n = 3 * N_LEGS * K
        k = np.repeat(np.arange(K), N_LEGS)
        i = np.tile(np.arange(N_LEGS), K)
        r = 3 * np.arange(N_LEGS * K)
        x, th = lay.x(k), lay.joint(k, 3 * i)
        B = Block
        self.jac = {"th": B(r, th, 3, 3), "q": B(r, x + Q0, 3, 4), "p": B(r, x + P0, 3, 3),
                    "foot": B(r, x + FEET0 + 3 * i, 3, 3)}
        self.hess = {"thth": B(th, th, 3, 3, "lower"), "qq": B(x + Q0, x + Q0, 4, 4, "lower"),
                     "qfoot": B(x + Q0, x + FEET0 + 3 * i, 4, 3), "qp": B(x + Q0, x + P0, 4, 3)}

    def row_keys(self):
        return np.repeat(np.arange(self.K), 3 * N_LEGS), np.tile(np.arange(3 * N_LEGS), self.K)

    def _kernel_args(self):
        return self.state.geom_array, self.shift

    def fill_values(self, xs, us, js, out):
        kernels.leg_kinematics_values(xs, js, *self._kernel_args(), *_KERNEL_MAPS, out)

    def add_jacobian(self, xs, us, js, pos, out):
        kernels.leg_kinematics_jacobian(xs, js, *self._kernel_args(), *_KERNEL_MAPS, pos, out)

    def add_hessian(self, xs, us, js, lam, pos, out):
        kernels.leg_kinematics_hessian(xs, js, lam, *self._kernel_args(), *_KERNEL_MAPS, pos, out)

    def locate(self, row):
        return row // (3 * N_LEGS), (row % (3 * N_LEGS)) // 3, "m"

    def _rel(self, xs):
        """(4K, 3) each foot's centre (its contact point raised by its radius) relative to the
        CoM (world frame), knot by knot, leg by leg."""
        rel = xs[:, FEET].reshape(self.K, N_LEGS, 3) - xs[:, None, P]
        rel[..., 2] += self.shift[:, 3]
        return rel.reshape(-1, 3)

    def values(self, xs, us, js):
        body = self._rel(xs).reshape(self.K, N_LEGS, 3) @ self.state.rot(xs)  # Rᵀ rel, leg by leg
        return (self.state.level(js, 0) - self.shift[:, :3] - body).ravel()

    def jac_values(self, xs, us, js):
        return take_blocks(self.jac, self.jac_parts(xs, us, js), self.name)

    def hess_values(self, xs, us, js, lam):
        return take_blocks(self.hess, self.hess_parts(xs, us, js, lam), self.name)

    def jac_parts(self, xs, us, js):
        N = self.K * N_LEGS
        q = np.repeat(xs[:, Q], N_LEGS, axis=0)
        rt = np.repeat(np.swapaxes(self.state.rot(xs), -1, -2), N_LEGS, axis=0)  # Rᵀ per leg
        return {"th": self.state.level(js, 1).reshape(N, 3, 3), "q": -srbd.rot_t_dq(self._rel(xs), q),
                "p": rt, "foot": -rt}

    def hess_parts(self, xs, us, js, lam):
        N = self.K * N_LEGS
        q = np.repeat(xs[:, Q], N_LEGS, axis=0)
        lam = lam.reshape(N, 3)
        thth = (lam[:, None, :] @ self.state.level(js, 2).reshape(N, 3, 9)).reshape(N, 3, 3)  # Σ_a λ_a H[a]
        g = 2.0 * srbd.rot_wq(lam, q)  # ∂²(λᵀRᵀ rel)/∂q∂rel
        return {"thth": thth, "qq": -2.0 * srbd.rot_qq(self._rel(xs), lam), "qfoot": -g, "qp": g}


class JointTorque(Group):
    """``−TORQUE_SHARE · τ_max ≤ J_i(θ_k,i)ᵀ(−R_kᵀ f_i,k) ≤ TORQUE_SHARE · τ_max`` for every leg i
    in contact during interval k (rows interval by interval, leg by leg, haa hfe kfe), N·m.
    IPOPT sees each row in units of its limit (``row_scale``)."""

    name = "joint_torque"
    needs_joints = True
    has_kernels = True

    def __init__(self, lay: Layout, model: Model, contact: np.ndarray, state: LegState | None = None):
        super().__init__()
        legs = legs_of(model)
        self.state = LegState(model, lay.K) if state is None else state
        k, i = (np.ascontiguousarray(a) for a in np.nonzero(contact[:-1]))  # (as the kernels' warm-up types)
        self.k, self.i = k, i
        self.n = 3 * len(k)
        limit = np.array([leg.torque_limit for leg in legs])  # (4, 3)
        self.limit = (TORQUE_SHARE * limit[i]).ravel()
        self.row_scale = 1.0 / self.limit
        r = 3 * np.arange(len(k))
        x, th, f = lay.x(k), lay.joint(k, 3 * i), lay.u(k, 3 * i)
        B = Block
        self.jac = {"th": B(r, th, 3, 3), "q": B(r, x + Q0, 3, 4), "f": B(r, f, 3, 3)}
        self.hess = {"thth": B(th, th, 3, 3, "lower"), "thq": B(th, x + Q0, 3, 4), "thf": B(th, f, 3, 3),
                     "qq": B(x + Q0, x + Q0, 4, 4, "lower"), "qf": B(x + Q0, f, 4, 3)}

    def bounds(self):
        return -self.limit, self.limit

    def row_keys(self):
        return np.repeat(self.k, 3), (3 * self.i[:, None] + np.arange(3)).ravel()

    def locate(self, row):
        return int(self.k[row // 3]), int(self.i[row // 3]), "N·m"

    def fill_values(self, xs, us, js, out):
        kernels.joint_torque_values(xs, us, js, self.k, self.i, self.state.geom_array, *_KERNEL_MAPS, out)

    def add_jacobian(self, xs, us, js, pos, out):
        kernels.joint_torque_jacobian(xs, us, js, self.k, self.i, self.state.geom_array, *_KERNEL_MAPS, pos, out)

    def add_hessian(self, xs, us, js, lam, pos, out):
        kernels.joint_torque_hessian(xs, us, js, self.k, self.i, lam, self.state.geom_array, *_KERNEL_MAPS, pos, out)

    def _take(self, xs, us):
        """Per row triple: the quaternion (M, 4), the rotation (M, 3, 3), the force (M, 3)."""
        return (xs[self.k][:, Q], self.state.rot(xs)[self.k],
                us.reshape(len(us), N_LEGS, 3)[self.k, self.i])

    def values(self, xs, us, js):
        _, rot, f = self._take(xs, us)
        J = self.state.level(js, 1)[self.k, self.i]
        g = (f[:, None, :] @ rot)[:, 0]  # Rᵀ f
        return -(g[:, None, :] @ J)[:, 0].ravel()

    def jac_values(self, xs, us, js):
        return take_blocks(self.jac, self.jac_parts(xs, us, js), self.name)

    def hess_values(self, xs, us, js, lam):
        return take_blocks(self.hess, self.hess_parts(xs, us, js, lam), self.name)

    def jac_parts(self, xs, us, js):
        q, rot, f = self._take(xs, us)
        J = self.state.level(js, 1)[self.k, self.i]
        H = self.state.level(js, 2)[self.k, self.i]
        g = (f[:, None, :] @ rot)[:, 0]  # Rᵀ f
        dg = srbd.rot_t_dq(f, q)  # (M, 3, 4) ∂(Rᵀf)/∂q
        Jt = np.swapaxes(J, -1, -2)
        th = -(g[:, None, :] @ H.reshape(-1, 3, 9)).reshape(-1, 3, 3)
        return {"th": th, "q": -Jt @ dg, "f": -Jt @ np.swapaxes(rot, -1, -2)}

    def hess_parts(self, xs, us, js, lam):
        q, rot, f = self._take(xs, us)
        M = len(self.k)
        lm = lam.reshape(M, 3)
        J = self.state.level(js, 1)[self.k, self.i]
        H = self.state.level(js, 2)[self.k, self.i]
        T = self.state.level(js, 3)[self.k, self.i]
        g = (f[:, None, :] @ rot)[:, 0]
        dg = srbd.rot_t_dq(f, q)
        w = (J @ lm[:, :, None])[:, :, 0]  # J λ
        hl = (H.transpose(0, 1, 3, 2) @ lm[:, None, :, None])[..., 0]  # (Hλ)[a, b] = Σ_j H[a, j, b] λ_j
        tg = (g[:, None, :] @ T.reshape(M, 3, 27)).reshape(M, 3, 9)  # Σ_a g_a T[a, j, b, c]
        thth = -(lm[:, None, :] @ tg).reshape(M, 3, 3)
        hlt = np.swapaxes(hl, -1, -2)
        return {"thth": thth, "thq": -hlt @ dg, "thf": -hlt @ np.swapaxes(rot, -1, -2),
                "qq": -2.0 * srbd.rot_qq(f, w), "qf": -2.0 * srbd.rot_wq(w, q)}


def joint_groups(lay: Layout, model: Model, contact: np.ndarray) -> list:
    """The groups ``solver.joint_limits`` adds (the layout holds the joint angles), sharing
    one ``LegState``."""
    state = LegState(model, lay.K)
    return [LegKinematics(lay, model, state), JointTorque(lay, model, contact, state)]
