"""The robot's joints in the NLP (``solver.joint_limits``; docs/decisions/joint-limits.md).

With joint limits on, a scenario's model must have legs (``model.robot``).  The joints enter
through the inverse kinematics of the state's feet, with no variables of their own: for a
knot k and a leg i, the foot's centre relative to its hip in the body frame

    y_k,i = R_kᵀ(p_i,k + r_i e_z − p_k) − h_i

(the contact point raised by the foot's radius along the world's vertical, as ``check``'s
robot limits take it) has the joint angles ``θ_k,i = IK_i(y_k,i)`` (the knee on its side;
``FootIK``), whose derivatives are those of the forward kinematics inverted,
``∂θ/∂y = J(θ)⁻¹`` (``fk_derivatives``).  The groups:

* ``JointTorque`` (3 rows per stance interval and leg): ``|τ| ≤ TORQUE_SHARE · τ_max`` with
  ``τ = J_i(θ)ᵀ(−R_kᵀ f_i,k)`` (``kinematics.joint_torques``);
* ``JointRange`` (a row per knot, leg and joint where needed): the angle inside its range
  less ``RANGE_MARGIN``, a knee ``KNEE_MARGIN`` from straight.  The feet's kinematic boxes,
  derived from the joint ranges, keep the joints in range nearly always, and a row on every
  angle would cost a third of the solve (docs/decisions/joint-limits.md), so the rows are
  generated: a solve whose plan takes a joint out of its range (``RangeWatch``) is solved
  again from that plan with rows at that joint around those knots (``range_rows``), and a
  last time with rows at that joint at every knot (``nlp.solve``).

The inverse kinematics has no value beyond the leg's reach and unbounded derivatives at a
straight knee, where an interior-point iterate may well be; the rows' inverse kinematics is
therefore bent smoothly there (``FootIK.angles``): exact while the knee is ``KNEE_MARGIN``
from straight, which ``JointRange`` asks of every plan.
"""

from __future__ import annotations

import numpy as np

from .. import srbd
from ..errors import InputError
from ..srbd import FEET, FEET0, LEGS, N_LEGS, P, P0, Q, Q0, Model
from .groups import Group
from .sparse import Block, Layout

#: rad kept inside each end of a joint's range (``JointRange``)
RANGE_MARGIN = 0.01
#: rad a knee keeps from straight, on its own side (``JointRange``, and a start's feet)
KNEE_MARGIN = 0.1
#: rad from a straight (or folded) knee the rows' inverse kinematics bends towards and never
#: reaches (``FootIK.angles``)
STRETCH_KNEE = 0.02
#: leg lengths (thigh + shank) below the abduction axis, in the leg's plane, down to which the
#: rows' inverse kinematics is exact (a foot nearer the axis is a singular pose)
AXIS_DEPTH = 0.1
#: the share of each motor's torque limit the plan may use
TORQUE_SHARE = 0.99
#: rad beyond ``range_bounds`` a plan's joint may be before its range gets rows (IPOPT's
#: tolerance on the rows it has)
RANGE_SLACK = 1e-6
#: knots each side of a joint out of range whose angles get rows in the next solve
RANGE_SPREAD = 2


def legs_of(model: Model):
    """The model's legs in the order LF, LH, RF, RH, or ``InputError`` for a model without."""
    if getattr(model, "robot", None) is None:
        raise InputError("solver.joint_limits: the model has no legs (the seed's box robot); name a robot "
                         "with legs (model.robot, e.g. \"unitree_go2\") or turn joint limits off")
    return [model.robot.leg(name) for name in LEGS]


def range_bounds(leg) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (3,): the angles ``JointRange`` keeps a leg's joints within: each
    range less ``RANGE_MARGIN``, and the knee on its side of straight, ``KNEE_MARGIN`` from
    straight and from folded (the inverse kinematics' knee, in (0, π) times its side, is
    compared unwrapped; the hip joints within half a turn of their range's middle)."""
    a = leg.lower + RANGE_MARGIN
    b = leg.upper - RANGE_MARGIN
    if leg.knee_sign < 0:
        a[2], b[2] = max(a[2], -np.pi + KNEE_MARGIN), min(b[2], -KNEE_MARGIN)
    else:
        a[2], b[2] = max(a[2], KNEE_MARGIN), min(b[2], np.pi - KNEE_MARGIN)
    if np.any(a >= b):
        j = int(np.argmax(a >= b))
        raise InputError(f"model.legs.{leg.name}.joints: the range of {('haa', 'hfe', 'kfe')[j]} leaves no room "
                         f"inside its margins ({RANGE_MARGIN} rad, the knee {KNEE_MARGIN} rad from straight)")
    return a, b


def range_table(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (4, 3): ``range_bounds`` of every leg, LF LH RF RH."""
    bounds = [range_bounds(leg) for leg in legs_of(model)]
    return np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])


def _in_turn(th: np.ndarray, mid: np.ndarray, joint: np.ndarray) -> np.ndarray:
    """The angles ``th`` as ``range_bounds`` compares them: a hip joint's shifted by whole turns
    to within half a turn of ``mid``, the knee's (``joint`` 2) as they are."""
    return np.where(joint == 2, th, th - 2 * np.pi * np.round((th - mid) / (2 * np.pi)))


def hip_shift(model: Model) -> np.ndarray:
    """(4, 4) per leg: ``−h_i`` (body frame, m; what turns a foot's centre relative to the CoM
    into its centre relative to its hip) and the foot radius ``r_i`` (m)."""
    return np.array([[-leg.hip[0], -leg.hip[1], -leg.hip[2], leg.foot_radius] for leg in legs_of(model)])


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


def _gathers(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A map's columns as gathers: entry s is ``coef[s] · base[idx[s]]`` (each column of the
    maps holds one ±1, a row of Xⁿ picking one component).  A gather, not a matrix product:
    the product of a few hundred rows by the order-3 map (120 columns) had BLAS start its
    threads, whose spinning then cost CPU time in everything after."""
    if np.any(np.count_nonzero(m, axis=0) > 1):  # pragma: no cover - the maps' construction
        raise AssertionError("a derivative map column with more than one entry")
    idx = np.argmax(np.abs(m), axis=0)
    return idx, m[idx, np.arange(m.shape[1])]


_GATHERS = [_gathers(m) for m in _MAPS]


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
    them are one constant linear map (``_MAPS``) of those, taken as a gather (``_gathers``)."""
    th = np.asarray(th, dtype=float)
    shape = th.shape[:-1]
    idx, coef = _GATHERS[order]
    flat = _base(geom, th)[:, idx] * coef
    out, start = [], 0
    for level in range(order + 1):
        size = 3 ** (level + 1)
        out.append(flat[:, start:start + size].reshape(shape + (3,) * (level + 1)))
        start += size
    return out


# --------------------------------------------------------------------------------------
# The inverse kinematics at the current point.

class _Jet:
    """A function of ``y`` (M, 3) with its derivatives: value ``v`` (M,), gradient ``g``
    (M, 3) and Hessian ``h`` (M, 3, 3) (forward-mode, for the inverse kinematics)."""

    __slots__ = ("v", "g", "h")
    __array_ufunc__ = None  # (an array times a jet is the jet's __rmul__)

    def __init__(self, v, g, h):
        self.v, self.g, self.h = v, g, h

    @classmethod
    def of(cls, y: np.ndarray, j: int) -> "_Jet":
        g = np.zeros(y.shape)
        g[:, j] = 1.0
        return cls(y[:, j].copy(), g, np.zeros(y.shape + (3,)))

    def map(self, f, f1, f2) -> "_Jet":
        """``f(self)`` from its value ``f`` and first and second derivatives ``f1``, ``f2``."""
        return _Jet(f, f1[:, None] * self.g, f1[:, None, None] * self.h
                    + f2[:, None, None] * self.g[:, :, None] * self.g[:, None, :])

    def pair(self, o: "_Jet", f, fa, fb, faa, fab, fbb) -> "_Jet":
        """``f(self, o)`` from its value and partial derivatives."""
        ga, gb = self.g, o.g
        outer = lambda u, w: u[:, :, None] * w[:, None, :]  # noqa: E731
        h = (fa[:, None, None] * self.h + fb[:, None, None] * o.h + faa[:, None, None] * outer(ga, ga)
             + fbb[:, None, None] * outer(gb, gb) + fab[:, None, None] * (outer(ga, gb) + outer(gb, ga)))
        return _Jet(f, fa[:, None] * ga + fb[:, None] * gb, h)

    def __add__(self, c):
        if isinstance(c, _Jet):
            return _Jet(self.v + c.v, self.g + c.g, self.h + c.h)
        return _Jet(self.v + c, self.g, self.h)

    def __sub__(self, c):
        return self + (-1.0 * c if isinstance(c, _Jet) else -c)

    def __rmul__(self, c):  # an array or number times the jet
        c = np.asarray(c, float)
        return _Jet(c * self.v, c[..., None] * self.g if c.ndim else c * self.g,
                    c[..., None, None] * self.h if c.ndim else c * self.h)

    def __mul__(self, o: "_Jet") -> "_Jet":
        one, zero = np.ones_like(self.v), np.zeros_like(self.v)
        return self.pair(o, self.v * o.v, o.v, self.v, zero, one, zero)


def _atan2(a: _Jet, b: _Jet) -> _Jet:
    r2 = a.v * a.v + b.v * b.v
    r4 = r2 * r2
    return a.pair(b, np.arctan2(a.v, b.v), b.v / r2, -a.v / r2, -2 * a.v * b.v / r4, (a.v * a.v - b.v * b.v) / r4,
                  2 * a.v * b.v / r4)


def _sqrt(a: _Jet) -> _Jet:
    r = np.sqrt(a.v)
    return a.map(r, 0.5 / r, -0.25 / (r * a.v))


def _acos(a: _Jet) -> _Jet:
    s = np.sqrt(1.0 - a.v * a.v)
    return a.map(np.arccos(a.v), -1.0 / s, -a.v / (s * s * s))


def _soft_clip(a: _Jet, lo: np.ndarray, hi: np.ndarray, width: np.ndarray) -> _Jet:
    """``a`` itself inside [lo, hi], beyond them bent smoothly (twice differentiable) towards
    ``lo − width`` and ``hi + width``, never reaching them (``x + w·tanh((a − x)/w)``)."""
    v, f1, f2 = a.v.copy(), np.ones_like(a.v), np.zeros_like(a.v)
    for edge, sign in ((hi, 1.0), (lo, -1.0)):
        out = sign * (a.v - edge) > 0.0
        t = np.tanh((a.v - edge) / width)
        sech2 = 1.0 - t * t
        v = np.where(out, edge + width * t, v)
        f1 = np.where(out, sech2, f1)
        f2 = np.where(out, -2.0 * t * sech2 / width, f2)
    return a.map(v, f1, f2)


class FootIK:
    """The joint angles of the (knot, leg) pairs ``k``, ``i`` (M,) by inverse kinematics of the
    state's feet, with their derivatives, computed once per point (IPOPT asks for the rows,
    their Jacobian and the Hessian at the same point): ``y`` (M, 3) the foot's centre
    relative to its hip (body frame), ``th`` (M, 3) the angles and ``A`` (M, 3, 3) ``∂θ/∂y``,
    ``th2`` (M, 3, 3, 3) ``∂²θ/∂y²`` (``angles``), ``fk`` the forward kinematics ``[p, J, H,
    T]`` at ``th`` (``fk_derivatives``), ``w`` (M, 3) the foot's centre relative to the CoM
    (world frame), ``q`` (M, 4) and ``R`` (M, 3, 3) the body's orientation."""

    def __init__(self, model: Model, k: np.ndarray, i: np.ndarray):
        legs = legs_of(model)
        self.k, self.i = k, i
        geom = geometry(legs)
        self.geom = {key: geom[key][i] for key in GEOMETRY_KEYS}
        self.shift = hip_shift(model)[i]  # (M, 4): −h, r
        self.d = np.array([legs[n].abduction_offset for n in i])
        self.knee = np.array([legs[n].knee_sign for n in i], float)
        l1, l2 = self.geom["l1"], self.geom["l2"]
        # the cosine of the knee angle: exact while the knee is KNEE_MARGIN from straight or
        # folded, bent smoothly towards STRETCH_KNEE beyond (``angles``)
        self.c_hi = np.cos(KNEE_MARGIN)
        self.c_width = np.cos(STRETCH_KNEE) - self.c_hi
        # and the foot's depth below the abduction axis in the leg's plane (squared): exact down
        # to AXIS_DEPTH leg lengths, bent towards half that
        L2 = (l1 + l2) ** 2
        self.depth2_lo = AXIS_DEPTH ** 2 * L2
        self.depth2_width = 0.75 * self.depth2_lo
        self._xs = None

    def inverse(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M, 3) the angles and (M,) reachable, exactly (no bend; ``RangeWatch``): the formula
        of ``kinematics.inverse_kinematics`` for every row at once, the angles not wrapped."""
        l1, l2, ox, oz, vy = (self.geom[key] for key in GEOMETRY_KEYS)
        r2 = y[:, 1] ** 2 + y[:, 2] ** 2
        ok = r2 > self.d ** 2
        vz = -np.sqrt(np.maximum(r2 - self.d ** 2, 0.0))
        q1 = np.arctan2(y[:, 2], y[:, 1]) - np.arctan2(vz, vy)
        ux, uz = y[:, 0] - ox, vz - oz
        D = (ux * ux + uz * uz - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        ok &= np.abs(D) <= 1.0
        q3 = self.knee * np.arccos(np.clip(D, -1.0, 1.0))
        q2 = np.arctan2(-ux, -uz) - np.arctan2(l2 * np.sin(q3), l1 + l2 * np.cos(q3))
        return np.stack([q1, q2, q3], axis=-1), ok

    def angles(self, y: np.ndarray, rows=slice(None)) -> list[_Jet]:
        """The three angles as functions of ``y`` (``_Jet``): ``inverse``'s formula, except
        that the knee's cosine D is bent smoothly (``_soft_clip``) where the knee is within
        ``KNEE_MARGIN`` of straight or folded, so that the angles have a value and bounded
        derivatives for every foot, beyond the leg's reach too (the rows then see a leg that
        will not stretch; ``RangeWatch`` holds the plan to where they are exact), for the pairs
        ``rows``."""
        l1, l2, ox, oz, vy = (self.geom[key][rows] for key in GEOMETRY_KEYS)
        y0, y1, y2 = (_Jet.of(y, j) for j in range(3))
        r2 = y1 * y1 + y2 * y2
        depth2 = _soft_clip(r2 - self.d[rows] ** 2, self.depth2_lo[rows], np.full(len(r2.v), np.inf),
                            self.depth2_width[rows])
        vz = -1.0 * _sqrt(depth2)
        q1 = _atan2(y2, y1) - _atan2(vz, _Jet(vy + 0 * vz.v, 0 * vz.g, 0 * vz.h))
        ux, uz = y0 - ox, vz - oz
        D = (1.0 / (2 * l1 * l2)) * (ux * ux + uz * uz - (l1 * l1 + l2 * l2))
        D = _soft_clip(D, -self.c_hi, self.c_hi, self.c_width)
        q3 = self.knee[rows] * _acos(D)
        s3 = q3.map(np.sin(q3.v), np.cos(q3.v), -np.sin(q3.v))
        c3 = q3.map(np.cos(q3.v), -np.sin(q3.v), -np.cos(q3.v))
        q2 = _atan2(-1.0 * ux, -1.0 * uz) - _atan2(l2 * s3, l2 * c3 + l1)
        return [q1, q2, q3]

    def at(self, xs: np.ndarray) -> "FootIK":
        if self._xs is not None and np.array_equal(xs, self._xs):
            return self
        self._xs = np.array(xs, dtype=float)
        k, i = self.k, self.i
        self.w = xs[:, FEET].reshape(len(xs), N_LEGS, 3)[k, i] - xs[k][:, P]
        self.w[:, 2] += self.shift[:, 3]
        self.q = xs[k][:, Q]
        self.R = srbd.quat_to_rot(self.q)
        self.y = (self.w[:, None, :] @ self.R)[:, 0] + self.shift[:, :3]  # Rᵀ w − h
        # Where the knee is KNEE_MARGIN from straight and from folded, the angles are the exact
        # inverse kinematics, with ∂θ/∂y = J⁻¹ and ∂²θ/∂y² from differentiating J(θ(y))·∂θ/∂y
        # = I; elsewhere (few rows, at few points) their bent form by ``angles``.
        th, ok = self.inverse(self.y)
        shallow = self.y[:, 1] ** 2 + self.y[:, 2] ** 2 - self.d ** 2 < self.depth2_lo
        self.bent = ~ok | shallow | (np.abs(th[:, 2]) < KNEE_MARGIN) | (np.abs(th[:, 2]) > np.pi - KNEE_MARGIN)
        self.th2 = None
        if self.bent.any():
            rows = np.nonzero(self.bent)[0]
            jets = self.angles(self.y[rows], rows)
            th[rows] = np.stack([j.v for j in jets], axis=-1)
            bent_A = np.stack([j.g for j in jets], axis=1)
            self.th2 = np.zeros(self.y.shape + (3, 3))
            self.th2[rows] = np.stack([j.h for j in jets], axis=1)
        self.th = th
        self.fk = fk_derivatives(self.geom, th, 3)
        J = self.fk[1]
        self.A = np.linalg.inv(np.where(self.bent[:, None, None], np.eye(3), J))
        if self.th2 is not None:
            self.A[self.bent] = bent_A
        return self

    def chain(self) -> np.ndarray:
        """``∂y/∂z`` (M, 3, 10) over each pair's ``z = (p, q, p_foot)``."""
        rt = np.swapaxes(self.R, -1, -2)
        Y = np.empty((len(self.k), 3, 10))
        Y[:, :, 0:3] = -rt
        Y[:, :, 3:7] = srbd.rot_t_dq(self.w, self.q)
        Y[:, :, 7:10] = rt
        return Y

    def add_curvature(self, full: np.ndarray, L_y: np.ndarray) -> None:
        """Adds to ``full`` (M, n ≥ 10, n) the Hessian of ``L_yᵀ y`` in ``z`` (y's own
        curvature: ``Rᵀ w`` in the quaternion, and in the quaternion and ``w = p_foot − p``)."""
        full[:, 3:7, 3:7] += 2.0 * srbd.rot_qq(self.w, L_y)
        qw = 2.0 * srbd.rot_wq(L_y, self.q)  # (M, 4, 3)
        for sl, blk in ((slice(7, 10), qw), (slice(0, 3), -qw)):
            full[:, 3:7, sl] += blk
            full[:, sl, 3:7] += np.swapaxes(blk, -1, -2)

    def theta_hessian(self, lam: np.ndarray) -> np.ndarray:
        """(M, 3, 3) ``Σ_e λ_e ∂²θ_e/∂y∂y``: ``−Aᵀ (Σ_d (Aᵀλ)_d H_d) A`` where the angles are
        exact, the bent angles' own second derivatives elsewhere."""
        A, H = self.A, self.fk[2]
        w = np.einsum("me,med->md", lam, A)
        out = -np.swapaxes(A, -1, -2) @ np.einsum("md,mdst->mst", w, H) @ A
        if self.th2 is not None:
            out[self.bent] = np.einsum("me,mebc->mbc", lam[self.bent], self.th2[self.bent])
        return out


# --------------------------------------------------------------------------------------
# The groups.

class _IKGroup(Group):
    """Rows of the pairs' joint angles through ``FootIK``."""

    def row_keys(self):
        return np.repeat(self.k, 3), (3 * self.i[:, None] + np.arange(3)).ravel()

    def _declare(self, lay: Layout, with_force: bool):
        k, i = self.k, self.i
        r = 3 * np.arange(len(k))
        x = lay.x(k)
        slots = {"p": (x + P0, 3), "q": (x + Q0, 4), "foot": (x + FEET0 + 3 * i, 3)}
        if with_force:
            slots["f"] = (lay.u(k, 3 * i), 3)
        cols = dict(zip(slots, (slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13))))
        self.jac = {name: Block(r, c, 3, m) for name, (c, m) in slots.items()}
        #: each block's columns of the (M, 3, 13) Jacobian, and rows and columns of the
        #: (M, 13, 13) Hessian, that ``_blocks`` takes its values from
        self._at = {"jac": {name: (slice(None), cols[name]) for name in slots}, "hess": {}}
        names = list(slots)
        self.hess = {}
        for a, na in enumerate(names):
            for nb in names[:a + 1]:
                if na == nb == "f":
                    continue  # (τ is linear in the force)
                (ca, ma), (cb, mb) = slots[na], slots[nb]
                self.hess[na + nb] = Block(ca, cb, ma, mb, "lower" if na == nb else "dense")
                self._at["hess"][na + nb] = (cols[na], cols[nb])

    def _blocks(self, full, which: str):
        """The values of the ``which`` ("jac" or "hess") blocks from ``full`` (M, rows, 13 or 10)."""
        return {name: full[:, r, c] for name, (r, c) in self._at[which].items()}


class JointTorque(_IKGroup):
    """``−TORQUE_SHARE · τ_max ≤ J_i(θ)ᵀ(−R_kᵀ f_i,k) ≤ TORQUE_SHARE · τ_max`` for every leg i
    in contact during interval k, ``θ = IK(y_k,i)`` (rows interval by interval, leg by leg, haa
    hfe kfe, N·m; IPOPT sees each row in units of its limit, ``row_scale``)."""

    name = "joint_torque"

    def __init__(self, lay: Layout, model: Model, contact: np.ndarray):
        super().__init__()
        legs = legs_of(model)
        self.k, self.i = (np.ascontiguousarray(a) for a in np.nonzero(contact[:-1]))
        self.ik = FootIK(model, self.k, self.i)
        self.n = 3 * len(self.k)
        limit = np.array([leg.torque_limit for leg in legs])  # (4, 3)
        self.limit = (TORQUE_SHARE * limit[self.i]).ravel()
        self.row_scale = 1.0 / self.limit
        self._declare(lay, with_force=True)
        self._cache = None

    def bounds(self):
        return -self.limit, self.limit

    def locate(self, row):
        return int(self.k[row // 3]), int(self.i[row // 3]), "N·m"

    def _force(self, us):
        return us.reshape(len(us), N_LEGS, 3)[self.k, self.i]

    def values(self, xs, us):
        s = self.ik.at(xs)
        g = -(self._force(us)[:, None, :] @ s.R)[:, 0]  # −Rᵀ f
        return np.einsum("ma,maj->mj", g, s.fk[1]).ravel()

    def _parts(self, xs, us):
        """The point's ``FootIK``, the force, ``g = −Rᵀf``, ``D = ∂τ/∂y`` (M, 3, 3),
        ``∂y/∂z`` and ``∂g/∂z`` (M, 3, 13) over ``z = (p, q, p_foot, f)``."""
        s = self.ik.at(xs)
        f = self._force(us)
        if self._cache is not None and s is self._cache[0] and np.array_equal(f, self._cache[1]) \
                and self._cache[2] is s._xs:
            return self._cache[3]
        g = -(f[:, None, :] @ s.R)[:, 0]
        M = len(self.k)
        Y = np.zeros((M, 3, 13))
        Y[:, :, :10] = s.chain()
        Gz = np.zeros((M, 3, 13))
        Gz[:, :, 3:7] = -srbd.rot_t_dq(f, s.q)
        Gz[:, :, 10:13] = -np.swapaxes(s.R, -1, -2)
        G = np.einsum("ma,maje->mje", g, s.fk[2])  # Σ_a g_a ∂J_aj/∂θ_e
        out = s, f, g, G, G @ s.A, Y, Gz
        self._cache = (s, f.copy(), s._xs, out)  # (the Jacobian and the Hessian at one point)
        return out

    def jac_parts(self, xs, us):
        s, f, g, G, D, Y, Gz = self._parts(xs, us)
        return self._blocks(D @ Y + np.swapaxes(s.fk[1], -1, -2) @ Gz, "jac")

    def hess_parts(self, xs, us, lam):
        s, f, g, G, D, Y, Gz = self._parts(xs, us)
        lm = lam.reshape(len(self.k), 3)
        J, H, T, A = s.fk[1], s.fk[2], s.fk[3], s.A
        L_y = np.einsum("mj,mjb->mb", lm, D)  # ∂(λᵀτ)/∂y
        L_g = np.einsum("maj,mj->ma", J, lm)  # ∂(λᵀτ)/∂g = J λ
        L_gy = np.einsum("maje,mj->mae", H, lm) @ A
        # ∂²(λᵀτ)/∂y²: through J(θ) twice, and through θ's own curvature
        L_yy = np.swapaxes(A, -1, -2) @ np.einsum("ma,mj,majef->mef", g, lm, T) @ A
        L_yy += s.theta_hessian(np.einsum("mj,mje->me", lm, G))
        Yt = np.swapaxes(Y, -1, -2)
        cross = Yt @ np.swapaxes(L_gy, -1, -2) @ Gz
        full = Yt @ L_yy @ Y + cross + np.swapaxes(cross, -1, -2)
        s.add_curvature(full, L_y)
        # g = −Rᵀ f's own curvature, in the quaternion and in the quaternion and the force
        full[:, 3:7, 3:7] -= 2.0 * srbd.rot_qq(f, L_g)
        qf = -2.0 * srbd.rot_wq(L_g, s.q)
        full[:, 3:7, 10:13] += qf
        full[:, 10:13, 3:7] += np.swapaxes(qf, -1, -2)
        return self._blocks(full, "hess")


class JointRange(_IKGroup):
    """``range_bounds`` ≤ ``θ_k,i,j`` ≤ ``range_bounds``, ``θ_k,i = IK(y_k,i)``, for the given
    ``rows`` (R, 3) of (knot, leg, joint) (rad; ``range_rows``: where a solve without them
    took a joint out of its range).  Each angle is taken within half a turn of its range's
    middle, the knee's unwrapped (``range_bounds``)."""

    name = "joint_range"

    def __init__(self, lay: Layout, model: Model, rows: np.ndarray):
        super().__init__()
        rows = np.unique(np.asarray(rows, dtype=np.int64).reshape(-1, 3), axis=0)
        pairs, self.pair = np.unique(rows[:, :2], axis=0, return_inverse=True)
        self.pair = np.ascontiguousarray(self.pair.ravel())
        self.k, self.i = (np.ascontiguousarray(a) for a in pairs.T)
        self.joint = np.ascontiguousarray(rows[:, 2])
        self.ik = FootIK(model, self.k, self.i)
        self.n = len(rows)
        lo, hi = range_table(model)
        leg_of_row = self.i[self.pair]
        self.lo, self.hi = lo[leg_of_row, self.joint], hi[leg_of_row, self.joint]
        self.mid = 0.5 * (self.lo + self.hi)
        self._declare(lay, with_force=False)
        r = np.arange(self.n)  # one row a block in the Jacobian
        self.jac = {name: Block(r, b.cols0[self.pair], 1, b.n) for name, b in self.jac.items()}

    def bounds(self):
        return self.lo, self.hi

    def row_keys(self):
        return self.k[self.pair], 3 * self.i[self.pair] + self.joint

    def locate(self, row):
        return int(self.k[self.pair[row]]), int(self.i[self.pair[row]]), "rad"

    def values(self, xs, us):
        return _in_turn(self.ik.at(xs).th[self.pair, self.joint], self.mid, self.joint)

    def jac_parts(self, xs, us):
        s = self.ik.at(xs)
        rows = (s.A @ s.chain())[self.pair, self.joint][:, None, :]  # (n, 1, 10)
        return self._blocks(rows, "jac")

    def hess_parts(self, xs, us, lam):
        s = self.ik.at(xs)
        lm = np.zeros((len(self.k), 3))
        np.add.at(lm, (self.pair, self.joint), lam)
        Y = s.chain()
        full = np.swapaxes(Y, -1, -2) @ s.theta_hessian(lm) @ Y
        s.add_curvature(full, np.einsum("me,meb->mb", lm, s.A))
        return self._blocks(full, "hess")


class RangeWatch:
    """Every leg's joint angles at every knot but the first (fixed), by the same inverse
    kinematics, to find where a plan leaves ``range_bounds`` (``range_rows``)."""

    def __init__(self, model: Model, K: int):
        k = np.repeat(np.arange(1, K), N_LEGS)
        i = np.tile(np.arange(N_LEGS), K - 1)
        self.ik = FootIK(model, k, i)
        lo, hi = range_table(model)
        self.lo, self.hi = lo[i], hi[i]

    def outside(self, xs: np.ndarray) -> np.ndarray:
        """(R, 3) (knot, leg, joint) where ``xs`` has a joint outside its range's margins, or a
        foot beyond its leg's reach (taken as its knee's), by the exact inverse kinematics."""
        th, ok = self.ik.inverse(self.ik.at(xs).y)
        th = _in_turn(th, 0.5 * (self.lo + self.hi), np.arange(3))
        bad = (th < self.lo - RANGE_SLACK) | (th > self.hi + RANGE_SLACK)
        bad[:, 2] |= ~ok
        m, j = np.nonzero(bad)
        return np.stack([self.ik.k[m], self.ik.i[m], j], axis=1)


def range_rows(watch: RangeWatch, xs: np.ndarray, rows: np.ndarray | None, K: int,
               spread: int | None = RANGE_SPREAD) -> np.ndarray | None:
    """The ``JointRange`` rows of the next solve, or None when ``xs`` keeps every joint in
    range: ``rows`` (the last solve's) with, for each joint ``xs`` takes out of its range,
    that joint at the knots within ``spread`` of it (all knots but the first for ``None``)."""
    out = watch.outside(xs)
    if not len(out):
        return None
    new = []
    for k, i, j in out:
        ks = np.arange(1, K) if spread is None else np.arange(max(1, k - spread), min(K, k + spread + 1))
        new.append(np.stack([ks, np.full_like(ks, i), np.full_like(ks, j)], axis=1))
    new = np.concatenate(new + ([] if rows is None else [np.asarray(rows).reshape(-1, 3)]))
    return np.unique(new, axis=0)


def joint_groups(lay: Layout, model: Model, contact: np.ndarray, rows: np.ndarray | None = None) -> list:
    """The groups ``solver.joint_limits`` adds: the torques, and the ranges at ``rows``
    (``range_rows``) when given."""
    groups = [JointTorque(lay, model, contact)]
    if rows is not None and len(rows):
        groups.append(JointRange(lay, model, rows))
    return groups
