"""Single rigid body dynamics (SRBD) of a quadruped with four massless legs.

Conventions (used everywhere in the package):

* legs are ordered LF, LH, RF, RH (left-front, left-hind, right-front, right-hind);
* state per knot ``x`` (25,): ``p`` CoM position (world, m) · ``v`` CoM velocity
  (world, m/s) · ``q = [s, v1, v2, v3]`` unit quaternion, scalar first, body→world ·
  ``ω`` angular velocity in the **body** frame (rad/s) · ``p1..p4`` foot positions
  (world, m);
* control per interval ``u`` (12,): ground reaction forces ``f1..f4`` (world, N);
* ZYX Euler angles ``(z, y, x)`` in degrees are successive rotations of the body
  about the **world** Z, then Y, then X axes: ``R = Rx(x) · Ry(y) · Rz(z)``.

Continuous dynamics of the 13 body states (``g = [0, 0, -g]``)::

    ṗ = v
    v̇ = (m g + Σ f_i) / m
    q̇ = ½ L(q) H ω            L(q) = [[s, -vᵀ], [v, s I + v̂]],  H = [0₁ₓ₃; I₃]
    ω̇ = I⁻¹ (Rᵀ τ − ω × I ω)   τ = Σ (p_i − p) × f_i  (world)

``dynamics`` evaluates them for all knots at once, ``jacobians`` gives the analytic
``A = ∂f/∂x`` (K, 13, 25) and ``B = ∂f/∂u`` (K, 13, 12).  The module needs numpy only.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import InputError

LEGS = ("LF", "LH", "RF", "RH")
N_LEGS = 4
NX = 25  # state size per knot
NU = 12  # control size per interval
NB = 13  # body states with dynamics

# Offsets of the state groups inside one knot's x (25,).
P, V, Q, W, FEET = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13), slice(13, 25)
P0, V0, Q0, W0, FEET0 = 0, 3, 6, 10, 13


def foot_slice(i: int) -> slice:
    """Slice of foot ``i`` (0..3, LF LH RF RH) inside a knot's state (25,)."""
    return slice(FEET0 + 3 * i, FEET0 + 3 * i + 3)


DEFAULT_MASS = 30.4213964625
DEFAULT_GRAVITY = 9.81
DEFAULT_INERTIA = (
    (0.88201174, -0.00137526, -0.00062895),
    (-0.00137526, 1.85452968, -0.00018922),
    (-0.00062895, -0.00018922, 1.97309185),
)
DEFAULT_BODY_SIZE = (1.02, 0.57, 0.168)
DEFAULT_LF_XY = (0.34, 0.19)
DEFAULT_LEG_HEIGHT = 0.336
DEFAULT_LF_TO_LH = 0.68
DEFAULT_LF_TO_RF = 0.38
DEFAULT_FRICTION = 1.0
DEFAULT_FORCE_LIMIT_FACTOR = 10.0


# --------------------------------------------------------------------------------------
# Small linear-algebra helpers, vectorised over leading axes.


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrices ``ŵ`` with ``ŵ a = w × a``: (..., 3) → (..., 3, 3)."""
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def quat_left(q: np.ndarray) -> np.ndarray:
    """Left-multiplication matrices ``L(q)`` with ``q ⊗ r = L(q) r``: (..., 4) → (..., 4, 4)."""
    q = np.asarray(q, dtype=float)
    out = np.empty(q.shape[:-1] + (4, 4))
    s, v = q[..., 0], q[..., 1:]
    out[..., 0, 0] = s
    out[..., 0, 1:] = -v
    out[..., 1:, 0] = v
    out[..., 1:, 1:] = s[..., None, None] * np.eye(3) + hat(v)
    return out


def quat_right(r: np.ndarray) -> np.ndarray:
    """Right-multiplication matrices ``R̄(r)`` with ``q ⊗ r = R̄(r) q``: (..., 4) → (..., 4, 4)."""
    r = np.asarray(r, dtype=float)
    out = np.empty(r.shape[:-1] + (4, 4))
    s, v = r[..., 0], r[..., 1:]
    out[..., 0, 0] = s
    out[..., 0, 1:] = -v
    out[..., 1:, 0] = v
    out[..., 1:, 1:] = s[..., None, None] * np.eye(3) - hat(v)
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a ⊗ b`` of scalar-first quaternions (..., 4)."""
    return np.einsum("...ij,...j->...i", quat_left(a), np.asarray(b, dtype=float))


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse for unit quaternions), (..., 4)."""
    q = np.array(q, dtype=float)
    q[..., 1:] *= -1.0
    return q


def quat_to_rot(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) body→world of quaternions (..., 4).

    The quadratic form ``R = (s² − vᵀv) I + 2 v vᵀ + 2 s v̂`` is used as it is, so for a
    non-unit ``q`` the result is ``|q|²`` times a rotation (this is what the NLP's
    derivatives assume).
    """
    q = np.asarray(q, dtype=float)
    s, v = q[..., 0], q[..., 1:]
    vv = np.einsum("...i,...i->...", v, v)
    eye = np.eye(3)
    return ((s * s - vv)[..., None, None] * eye + 2.0 * v[..., :, None] * v[..., None, :]
            + 2.0 * s[..., None, None] * hat(v))


def _rot_quadratic_tensor() -> np.ndarray:
    """Constant C (3, 3, 4, 4), symmetric in its last two axes, with ``R(q)_ij = qᵀ C_ij q``."""
    basis = np.eye(4)
    c = np.empty((3, 3, 4, 4))
    for a in range(4):
        for b in range(4):
            if a == b:
                c[:, :, a, b] = quat_to_rot(basis[a])
            else:
                c[:, :, a, b] = 0.5 * (quat_to_rot(basis[a] + basis[b])
                                       - quat_to_rot(basis[a]) - quat_to_rot(basis[b]))
    return c


ROT_C = _rot_quadratic_tensor()
QUAT_BASIS_LEFT = quat_left(np.eye(4))  # (4, 4, 4): L(e_a), with L(q) = Σ_a q_a L(e_a)

# The derivatives of the rotation's quadratic form, R(q)_ij = qᵀ C_ij q, for all knots at
# once: C contracted as one matrix product each (an einsum of three operands loops in
# Python-speed C).  The NLP's groups use these; the compiled kernels use ROT_C itself.
_C_IJ_AB = ROT_C.reshape(9, 16)                        # (i j) × (a b)
_C_JB_AI = ROT_C.transpose(1, 3, 2, 0).reshape(12, 12)  # (j b) × (a i)
_C_IB_JA = ROT_C.transpose(0, 3, 1, 2).reshape(12, 12)  # (i b) × (j a)


def _outer(a, b):
    """Outer products ready to be contracted: (..., p), (..., r) → (..., p·r)."""
    return (a[..., :, None] * b[..., None, :]).reshape(a.shape[:-1] + (a.shape[-1] * b.shape[-1],))


def rot_t_apply(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``R(q)ᵀ w`` for (..., 4) quaternions and (..., 3) vectors."""
    return np.einsum("...ji,...j->...i", quat_to_rot(q), w)


def rot_t_dq(w: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``∂(R(q)ᵀ w)/∂q`` (..., 3, 4): row j, column a = 2 Σ_ib C_ijab w_i q_b; w (..., 3), q (..., 4)."""
    return 2.0 * (_outer(w, q) @ _C_IB_JA).reshape(w.shape[:-1] + (3, 4))


def rot_qq(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``Σ_ij u_i w_j C_ij`` (..., 4, 4): half the Hessian in q of ``uᵀ R(q) w``; u, w (..., 3)."""
    return (_outer(u, w) @ _C_IJ_AB).reshape(u.shape[:-1] + (4, 4))


def rot_wq(w: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``[a, i] = Σ_jb C_ijab w_j q_b`` (..., 4, 3): half of ∂²(τᵀR(q)w)/∂q∂τ; w (..., 3), q (..., 4)."""
    return (_outer(w, q) @ _C_JB_AI).reshape(w.shape[:-1] + (4, 3))


def quat_exp(phi: np.ndarray) -> np.ndarray:
    """``exp([0, φ]) = [cos|φ|, sin|φ| φ/|φ|]`` for (..., 3) → (..., 4), exact at φ = 0."""
    phi = np.asarray(phi, dtype=float)
    theta = np.linalg.norm(phi, axis=-1)
    out = np.empty(phi.shape[:-1] + (4,))
    out[..., 0] = np.cos(theta)
    out[..., 1:] = np.sinc(theta / np.pi)[..., None] * phi
    return out


# The exponential quaternion step ``e = exp(½ ω dt)`` and its derivatives (for the NLP).

#: below this angle (rad) ``sinc_terms`` uses its series (also the compiled kernels' switch)
SERIES_BELOW = 0.1


def sinc_terms(theta: np.ndarray):
    """``s = sinθ/θ``, ``a = s'/θ``, ``b = a'/θ`` (each (N,)), by series near θ = 0."""
    th = np.asarray(theta, dtype=float)
    t2 = th * th
    small = th < SERIES_BELOW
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
    s, a, _ = sinc_terms(theta)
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
    s, a, b = sinc_terms(theta)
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


def quat_log(q: np.ndarray) -> np.ndarray:
    """Inverse of ``quat_exp`` on unit quaternions: (..., 4) → φ (..., 3), |φ| ≤ π."""
    q = np.asarray(q, dtype=float)
    s = np.clip(q[..., 0], -1.0, 1.0)
    vn = np.linalg.norm(q[..., 1:], axis=-1)
    theta = np.arctan2(vn, s)
    scale = np.where(vn > 1e-12, theta / np.where(vn > 1e-12, vn, 1.0), 1.0 / np.where(s != 0, s, 1.0))
    return scale[..., None] * q[..., 1:]


def quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle (rad) between orientations given by unit quaternions a and b."""
    d = np.abs(np.einsum("...i,...i->...", a, b)) / (
        np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return 2.0 * np.arccos(np.clip(d, -1.0, 1.0))


def slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation from unit quaternion a (4,) to b (4,) at fractions t (N,)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a @ b < 0.0:
        b = -b
    rel = quat_mul(quat_conj(a), b)
    phi = quat_log(rel)
    t = np.asarray(t, dtype=float)
    return quat_mul(np.broadcast_to(a, t.shape + (4,)), quat_exp(t[..., None] * phi))


def _axis_quat(axis: int, angle: np.ndarray) -> np.ndarray:
    angle = np.asarray(angle, dtype=float)
    out = np.zeros(angle.shape + (4,))
    out[..., 0] = np.cos(angle / 2.0)
    out[..., 1 + axis] = np.sin(angle / 2.0)
    return out


def euler_zyx_to_quat(euler_zyx_deg) -> np.ndarray:
    """Quaternion (..., 4) of ZYX Euler angles ``(z, y, x)`` in degrees, ``R = Rx·Ry·Rz``."""
    e = np.radians(np.asarray(euler_zyx_deg, dtype=float))
    qz = _axis_quat(2, e[..., 0])
    qy = _axis_quat(1, e[..., 1])
    qx = _axis_quat(0, e[..., 2])
    return quat_mul(quat_mul(qx, qy), qz)


def euler_zyx_to_rot(euler_zyx_deg) -> np.ndarray:
    """Rotation matrix (..., 3, 3) of ZYX Euler angles ``(z, y, x)`` in degrees."""
    return quat_to_rot(euler_zyx_to_quat(euler_zyx_deg))


def rot_to_euler_zyx(r: np.ndarray) -> np.ndarray:
    """ZYX Euler angles ``(z, y, x)`` in degrees (..., 3) of rotations (..., 3, 3), ``R = Rx·Ry·Rz``."""
    r = np.asarray(r, dtype=float)
    y = np.arcsin(np.clip(r[..., 0, 2], -1.0, 1.0))
    z = np.arctan2(-r[..., 0, 1], r[..., 0, 0])
    x = np.arctan2(-r[..., 1, 2], r[..., 2, 2])
    return np.degrees(np.stack([z, y, x], axis=-1))


def quat_to_euler_zyx(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles ``(z, y, x)`` in degrees of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=float)
    return rot_to_euler_zyx(quat_to_rot(q / np.linalg.norm(q, axis=-1, keepdims=True)))


# --------------------------------------------------------------------------------------
# The model.


def _number(name: str, value, *, positive: bool = True) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not np.isfinite(x):
        raise InputError(f"{name}: must be finite, got {value!r}")
    if positive and x <= 0.0:
        raise InputError(f"{name}: must be positive, got {x:g}")
    return x


def _vector(name: str, value, n: int) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected {n} numbers, got {value!r}") from None
    if arr.shape != (n,):
        raise InputError(f"{name}: expected {n} numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return tuple(float(a) for a in arr)


def _matrix(name: str, value, shape: tuple) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected numbers of shape {shape}, got {value!r}") from None
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite numbers of shape {shape}")
    return arr


def box_inertia(mass: float, size) -> tuple[tuple[float, ...], ...]:
    """Inertia (kg·m²) of a uniform box of ``mass`` (kg) and ``size = (lx, ly, lz)`` (m)."""
    lx, ly, lz = size
    return ((mass * (ly * ly + lz * lz) / 12.0, 0.0, 0.0),
            (0.0, mass * (lx * lx + lz * lz) / 12.0, 0.0),
            (0.0, 0.0, mass * (lx * lx + ly * ly) / 12.0))


@dataclass(frozen=True)
class Model:
    """A fixed description of the robot; validated on construction.

    Units: mass kg, gravity m/s² (acting along −z), inertia kg·m² about the CoM in the
    body frame, body size ``(lx, ly, lz)`` m, feet: LF foot ``(x, y)`` relative to the
    CoM, common leg height ``h`` (from the body's underside to the ground), distances
    LF→LH (along −x) and LF→RF (along −y).  Nominal foot z is ``−(h + lz/2)``.
    ``force_limit_factor`` bounds every force component by ``factor · m · g``.
    ``swing_height`` (m, ≥ 0; 0 = no requirement): every swing lifts its foot at least
    this high above the ground at its middle knot (see ``swing``).
    ``swing_clearance`` (m, ≥ 0) and ``max_stance_slope_deg`` (degrees, in (0, 90)) act on
    terrain only (``nlp.terrain_groups``): a swing foot's least height above the surface,
    and the steepest ground a stance foot may stand on.

    A real robot (``model.robot``: a robot of the library or a robot file, see
    ``quadruped_gui/model/robot.py``) sets three more: ``feet`` the (4, 3) nominal feet
    relative to the CoM (contact points, all at ``z = −stand_height``), ``boxes`` the
    (lower, upper) corners of each foot's kinematic box, (2, 4, 3), and ``robot`` the
    ``model.robot.Robot`` itself (its legs, joints and limits; this module never looks
    inside it). With ``feet`` and ``boxes`` set, ``lf_xy``, ``leg_height``, ``lf_to_lh``
    and ``lf_to_rf`` play no part; ``body_size`` is then only what the window draws.
    """

    mass: float = DEFAULT_MASS
    gravity: float = DEFAULT_GRAVITY
    inertia: tuple = DEFAULT_INERTIA
    body_size: tuple = DEFAULT_BODY_SIZE
    lf_xy: tuple = DEFAULT_LF_XY
    leg_height: float = DEFAULT_LEG_HEIGHT
    lf_to_lh: float = DEFAULT_LF_TO_LH
    lf_to_rf: float = DEFAULT_LF_TO_RF
    friction: float = DEFAULT_FRICTION
    force_limit_factor: float = DEFAULT_FORCE_LIMIT_FACTOR
    swing_height: float = 0.0
    swing_clearance: float = 0.0
    max_stance_slope_deg: float = 30.0
    feet: tuple | None = None
    boxes: tuple | None = None
    robot: object = dataclasses.field(default=None, hash=False, repr=False)

    def __post_init__(self):
        set_ = object.__setattr__
        if (self.feet is None) != (self.boxes is None):
            raise InputError("model: a robot's nominal feet and kinematic boxes come together")
        if self.feet is not None:
            feet = _matrix("nominal feet", self.feet, (4, 3))
            boxes = _matrix("kinematic boxes", self.boxes, (2, 4, 3))
            if np.ptp(feet[:, 2]) > 1e-9 or feet[0, 2] >= 0.0:
                raise InputError("nominal feet: must all lie at one height below the CoM")
            for i, leg in enumerate(LEGS):
                if np.any(boxes[0, i] >= boxes[1, i]):
                    raise InputError(f"kinematic box of {leg}: each lower bound must be below its upper bound")
                if np.any(feet[i] < boxes[0, i]) or np.any(feet[i] > boxes[1, i]):
                    raise InputError(f"kinematic box of {leg}: must hold the nominal foot")
            set_(self, "feet", tuple(tuple(float(a) for a in row) for row in feet))
            set_(self, "boxes", tuple(tuple(tuple(float(a) for a in row) for row in b) for b in boxes))
        set_(self, "mass", _number("mass", self.mass))
        set_(self, "gravity", _number("gravity", self.gravity))
        set_(self, "leg_height", _number("leg height", self.leg_height))
        set_(self, "lf_to_lh", _number("LF→LH distance", self.lf_to_lh))
        set_(self, "lf_to_rf", _number("LF→RF distance", self.lf_to_rf))
        set_(self, "friction", _number("friction coefficient", self.friction))
        set_(self, "force_limit_factor", _number("force limit factor", self.force_limit_factor))
        set_(self, "swing_height", _number("swing height", self.swing_height, positive=False))
        if self.swing_height < 0.0:
            raise InputError(f"swing height: must be ≥ 0, got {self.swing_height:g}")
        set_(self, "swing_clearance", _number("swing clearance", self.swing_clearance, positive=False))
        if self.swing_clearance < 0.0:
            raise InputError(f"swing clearance: must be ≥ 0, got {self.swing_clearance:g}")
        set_(self, "max_stance_slope_deg", _number("max stance slope", self.max_stance_slope_deg))
        if not self.max_stance_slope_deg < 90.0:
            raise InputError(f"max stance slope: must be below 90°, got {self.max_stance_slope_deg:g}")
        size = _vector("body size", self.body_size, 3)
        for name, s in zip(("length x", "width y", "height z"), size):
            if s <= 0.0:
                raise InputError(f"body size: {name} must be positive, got {s:g}")
        set_(self, "body_size", size)
        set_(self, "lf_xy", _vector("LF foot position", self.lf_xy, 2))
        try:
            inertia = np.asarray(self.inertia, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"inertia: expected a 3×3 matrix, got {self.inertia!r}") from None
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise InputError("inertia: expected a finite 3×3 matrix")
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
            raise InputError("inertia: must be symmetric")
        eig = np.linalg.eigvalsh(inertia)
        if eig.min() <= 1e-12 * max(1.0, eig.max()):
            raise InputError(
                f"inertia: must be positive definite (smallest eigenvalue {eig.min():.4g} kg·m²)")
        set_(self, "inertia", tuple(tuple(float(a) for a in row) for row in inertia))

    @classmethod
    def from_entries(cls, *, ixx, iyy, izz, ixy=0.0, ixz=0.0, iyz=0.0, **kw) -> "Model":
        """Model from the 6 independent inertia entries (kg·m²) and other fields."""
        vals = {k: _number("I" + k[1:], v, positive=False)
                for k, v in dict(ixx=ixx, iyy=iyy, izz=izz, ixy=ixy, ixz=ixz, iyz=iyz).items()}
        inertia = ((vals["ixx"], vals["ixy"], vals["ixz"]),
                   (vals["ixy"], vals["iyy"], vals["iyz"]),
                   (vals["ixz"], vals["iyz"], vals["izz"]))
        return cls(inertia=inertia, **kw)

    def with_box_inertia(self) -> "Model":
        """"adjust I": this model with the inertia of a uniform box of its mass and size."""
        return self.replace(inertia=box_inertia(self.mass, self.body_size))

    def replace(self, **changes) -> "Model":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # Derived quantities ----------------------------------------------------------
    @cached_property
    def inertia_matrix(self) -> np.ndarray:
        """(3, 3) body frame, kg·m²."""
        return np.array(self.inertia, dtype=float)

    @cached_property
    def inertia_inv(self) -> np.ndarray:
        """(3, 3) body frame, 1/(kg·m²)."""
        return np.linalg.inv(self.inertia_matrix)

    @property
    def stand_height(self) -> float:
        """Height of the CoM above the feet at the nominal stance, ``h + lz/2`` (m); a real
        robot's own."""
        if self.feet is not None:
            return -self.feet[0][2]
        return self.leg_height + self.body_size[2] / 2.0

    @cached_property
    def nominal_feet(self) -> np.ndarray:
        """(4, 3) nominal foot positions relative to the CoM, body frame, m (LF LH RF RH)."""
        if self.feet is not None:
            return np.array(self.feet, dtype=float)
        x, y = self.lf_xy
        z = -self.stand_height
        dx, dy = self.lf_to_lh, self.lf_to_rf
        return np.array([[x, y, z], [x - dx, y, z], [x, y - dy, z], [x - dx, y - dy, z]])

    @cached_property
    def hips(self) -> np.ndarray:
        """(4, 3) where the legs leave the body (for drawing): the seed's under its feet on
        the body's underside, a real robot's at its hip joints; body frame, m."""
        if self.robot is not None:
            return np.array([self.robot.leg(leg).hip for leg in LEGS], dtype=float)
        hips = self.nominal_feet.copy()
        hips[:, 2] = -self.body_size[2] / 2.0
        return hips

    @cached_property
    def foot_lower(self) -> np.ndarray:
        """(4, 3) lower corner of each foot's kinematic box, body frame relative to the CoM, m."""
        if self.boxes is not None:
            return np.array(self.boxes[0], dtype=float)
        lx, ly, _ = self.body_size
        lower = self.nominal_feet - np.array([lx / 2.0, ly / 2.0, 0.0])
        lower[:, 2] = -1.3 * self.stand_height
        return lower

    @cached_property
    def foot_upper(self) -> np.ndarray:
        """(4, 3) upper corner of each foot's kinematic box, body frame relative to the CoM, m."""
        if self.boxes is not None:
            return np.array(self.boxes[1], dtype=float)
        lx, ly, _ = self.body_size
        upper = self.nominal_feet + np.array([lx / 2.0, ly / 2.0, 0.0])
        upper[:, 2] = -0.7 * self.stand_height
        return upper

    @property
    def weight(self) -> float:
        """m g (N)."""
        return self.mass * self.gravity

    @property
    def force_limit(self) -> float:
        """Bound on every force component (N)."""
        return self.force_limit_factor * self.weight

    def stance(self, position, quat) -> np.ndarray:
        """(4, 3) world feet of the nominal stance of a pose, put on the ground (z = 0)."""
        feet = np.asarray(position, float) + self.nominal_feet @ quat_to_rot(np.asarray(quat, float)).T
        feet[:, 2] = 0.0
        return feet


# --------------------------------------------------------------------------------------
# Dynamics and analytic Jacobians, vectorised over knots.


def _split(x: np.ndarray):
    x = np.asarray(x, dtype=float)
    return (x[..., P], x[..., V], x[..., Q], x[..., W],
            x[..., FEET].reshape(x.shape[:-1] + (N_LEGS, 3)))


def torque(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """World torque about the CoM ``τ = Σ (p_i − p) × f_i`` (K, 3) N·m."""
    p, _, _, _, feet = _split(x)
    f = np.asarray(u, dtype=float).reshape(u.shape[:-1] + (N_LEGS, 3))
    return np.cross(feet - p[..., None, :], f).sum(axis=-2)


def dynamics(model: Model, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Time derivative of the 13 body states, (K, 25), (K, 12) → (K, 13)."""
    p, v, q, w, feet = _split(x)
    u = np.asarray(u, dtype=float)
    f = u.reshape(u.shape[:-1] + (N_LEGS, 3))
    out = np.empty(x.shape[:-1] + (NB,))
    out[..., P] = v
    out[..., V] = f.sum(axis=-2) / model.mass
    out[..., 5] -= model.gravity
    wq = np.zeros(w.shape[:-1] + (4,))
    wq[..., 1:] = w
    out[..., Q] = 0.5 * quat_mul(q, wq)
    inertia = model.inertia_matrix
    tau_b = rot_t_apply(q, torque(x, u))
    iw = w @ inertia.T
    out[..., W] = (tau_b - np.cross(w, iw)) @ model.inertia_inv.T
    return out


def jacobians(model: Model, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Analytic ``A = ∂f/∂x`` (K, 13, 25) and ``B = ∂f/∂u`` (K, 13, 12) of ``dynamics``."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    k = x.shape[0]
    p, v, q, w, feet = _split(x)
    f = u.reshape(k, N_LEGS, 3)
    inertia, inv = model.inertia_matrix, model.inertia_inv
    rot = quat_to_rot(q)
    rt = np.swapaxes(rot, -1, -2)
    a = np.zeros((k, NB, NX))
    b = np.zeros((k, NB, NU))
    eye3 = np.eye(3)
    a[:, P, V] = eye3
    for i in range(N_LEGS):
        b[:, V, 3 * i:3 * i + 3] = eye3 / model.mass
    # q̇ = ½ q ⊗ [0, ω]
    wq = np.zeros((k, 4))
    wq[:, 1:] = w
    a[:, Q, Q] = 0.5 * quat_right(wq)
    a[:, Q, W] = 0.5 * quat_left(q)[:, :, 1:]
    # ω̇ = I⁻¹ (Rᵀ τ − ω × I ω)
    tau = torque(x, u)
    fh = hat(f)  # (K, 4, 3, 3)
    r = feet - p[:, None, :]
    rh = hat(r)
    a[:, W, P] = inv @ rt @ fh.sum(axis=1)
    for i in range(N_LEGS):
        a[:, W, foot_slice(i)] = -inv @ rt @ fh[:, i]
        b[:, W, 3 * i:3 * i + 3] = inv @ rt @ rh[:, i]
    iw = w @ inertia.T
    a[:, W, W] = inv @ (hat(iw) - hat(w) @ inertia)
    a[:, W, Q] = inv @ rot_t_dq(tau, q)
    return a, b
