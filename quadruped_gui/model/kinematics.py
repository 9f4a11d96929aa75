"""Analytic kinematics of a 3-DoF leg (hip abduction/adduction, hip flexion, knee), numpy only.

The leg's geometry and joint conventions are ``robot.Leg``'s (docs/robots.md).  With ``q =
(q1, q2, q3)`` (haa, hfe, kfe), side ``s`` (+1 left, −1 right), lateral offset ``d``, HFE
offset ``(ox, oz)``, thigh ``l1`` and shank ``l2``, the foot's centre relative to the hip in the
base frame is::

    p(q) = Rx(q1) · (ox + ux,  s·d,  oz + uz)
    ux = −l1 sin q2 − l2 sin(q2 + q3),   uz = −l1 cos q2 − l2 cos(q2 + q3)

and ``det ∂p/∂q = −(oz + uz) · l1 · l2 · sin q3``: the leg is singular when it is stretched
(or folded, ``sin q3 = 0``) or when its foot is on the abduction axis in the leg's plane
(``oz + uz = 0``).  Every function takes arrays of any leading shape (knots): ``q`` (…, 3) rad,
positions (…, 3) m, base frame unless said otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import Leg

# Below these the leg is reported near-singular: |sin q3| (stretched or folded knee) and the
# foot's distance from the abduction axis in the leg's plane over the leg's length.
STRETCH_TOL = 0.05
AXIS_TOL = 0.05


def _rx(q1):
    c, s = np.cos(q1), np.sin(q1)
    return c, s


def foot_position(leg: Leg, q) -> np.ndarray:
    """(…, 3) the foot's centre relative to the hip, base frame, m, for joint angles ``q`` (…, 3)."""
    q = np.asarray(q, dtype=float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    l1, l2 = leg.thigh, leg.shank
    ox, oz = leg.hfe_offset
    ux = -l1 * np.sin(q2) - l2 * np.sin(q2 + q3)
    uz = -l1 * np.cos(q2) - l2 * np.cos(q2 + q3)
    vy, vz = leg.side * leg.abduction_offset, oz + uz
    c, s = _rx(q1)
    return np.stack([ox + ux, c * vy - s * vz, s * vy + c * vz], axis=-1)


def knee_position(leg: Leg, q) -> np.ndarray:
    """(…, 3) the knee relative to the hip, base frame, m (for drawing the leg)."""
    q = np.asarray(q, dtype=float)
    q1, q2 = q[..., 0], q[..., 1]
    ox, oz = leg.hfe_offset
    kx, kz = -leg.thigh * np.sin(q2), -leg.thigh * np.cos(q2)
    vy, vz = leg.side * leg.abduction_offset, oz + kz
    c, s = _rx(q1)
    return np.stack([ox + kx, c * vy - s * vz, s * vy + c * vz], axis=-1)


def foot_jacobian(leg: Leg, q) -> np.ndarray:
    """(…, 3, 3) ``∂p/∂q``: the foot centre's position relative to the hip (base frame) with
    respect to the joint angles, m/rad."""
    q = np.asarray(q, dtype=float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    l1, l2 = leg.thigh, leg.shank
    oz = leg.hfe_offset[1]
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    ux = -l1 * np.sin(q2) - l2 * s23
    uz = -l1 * np.cos(q2) - l2 * c23
    vy, vz = leg.side * leg.abduction_offset, oz + uz
    c, s = _rx(q1)
    zero = np.zeros_like(q1)
    # columns in the abducted frame: e_x × v, ∂u/∂q2 = (uz, −ux), ∂u/∂q3 = l2 (−cos q23, sin q23)
    cols = [(zero, -vz, vy), (uz, zero, -ux), (-l2 * c23, zero, l2 * s23)]
    J = np.empty(q.shape[:-1] + (3, 3))
    for k, (ax, ay, az) in enumerate(cols):
        J[..., 0, k] = ax
        J[..., 1, k] = c * ay - s * az
        J[..., 2, k] = s * ay + c * az
    return J


def wrap_into_range(leg: Leg, q) -> np.ndarray:
    """(…, 3) ``q`` shifted by whole turns into each joint's range where a turn does that."""
    q = np.array(q, dtype=float)
    lo, hi = leg.lower, leg.upper
    for _ in range(2):
        q = np.where(q < lo, q + 2 * np.pi * np.ceil((lo - q) / (2 * np.pi)), q)
        q = np.where(q > hi, q - 2 * np.pi * np.ceil((q - hi) / (2 * np.pi)), q)
    return q


@dataclass(frozen=True)
class InverseKinematics:
    """The joint angles for given feet: ``q`` (…, 3) rad (for an unreachable foot, the pose
    nearest to it along the leg's stretch); ``reachable`` (…,) bool; ``excess`` (…,) m, how far
    the foot lies outside the leg's workspace (0 when reachable); ``in_range`` (…,) bool, every
    joint within its range; ``singular`` (…,) the near-singularity: "" none, "stretched",
    "folded", "foot on the abduction axis"."""

    q: np.ndarray
    reachable: np.ndarray
    excess: np.ndarray
    in_range: np.ndarray
    singular: np.ndarray


def inverse_kinematics(leg: Leg, p) -> InverseKinematics:
    """Joint angles (our convention, knee direction per ``leg.knee``) putting the foot's centre at
    ``p`` (…, 3) relative to the hip, base frame, m.  The foot is taken below the abduction
    axis in the leg's plane (``oz + uz`` < 0, the standing branch)."""
    p = np.asarray(p, dtype=float)
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    l1, l2 = leg.thigh, leg.shank
    ox, oz = leg.hfe_offset
    d = leg.abduction_offset
    r2 = py * py + pz * pz
    lateral_excess = np.maximum(d - np.sqrt(r2), 0.0)
    vz = -np.sqrt(np.maximum(r2 - d * d, 0.0))
    q1 = np.arctan2(pz, py) - np.arctan2(vz, leg.side * d)
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    ux, uz = px - ox, vz - oz
    rho = np.hypot(ux, uz)
    reach_excess = np.maximum(rho - (l1 + l2), 0.0) + np.maximum(abs(l1 - l2) - rho, 0.0)
    D = np.clip((rho * rho - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
    q3 = leg.knee_sign * np.arccos(D)
    q2 = np.arctan2(-ux, -uz) - np.arctan2(l2 * np.sin(q3), l1 + l2 * np.cos(q3))
    q = wrap_into_range(leg, np.stack([q1, q2, q3], axis=-1))
    excess = lateral_excess + reach_excess
    reachable = excess <= 1e-12
    in_range = np.all((q >= leg.lower - 1e-12) & (q <= leg.upper + 1e-12), axis=-1)
    return InverseKinematics(q=q, reachable=reachable, excess=excess, in_range=in_range,
                             singular=singularity(leg, q))


def singularity(leg: Leg, q) -> np.ndarray:
    """(…,) for each pose "" (regular), "stretched", "folded" (``|sin q3|`` < ``STRETCH_TOL``)
    or "foot on the abduction axis" (the foot within ``AXIS_TOL`` leg lengths of it in the leg's
    plane)."""
    q = np.asarray(q, dtype=float)
    q2, q3 = q[..., 1], q[..., 2]
    l1, l2 = leg.thigh, leg.shank
    w = leg.hfe_offset[1] - l1 * np.cos(q2) - l2 * np.cos(q2 + q3)
    out = np.full(q.shape[:-1], "", dtype=object)
    out = np.where(np.abs(w) < AXIS_TOL * (l1 + l2), "foot on the abduction axis", out)
    near = np.abs(np.sin(q3)) < STRETCH_TOL
    out = np.where(near & (np.cos(q3) > 0), "stretched", out)
    out = np.where(near & (np.cos(q3) < 0), "folded", out)
    return out


def joint_torques(leg: Leg, q, force, rotation=None) -> np.ndarray:
    """(…, 3) joint torques, N·m, holding the world-frame contact force ``force`` (…, 3) N (the
    ground's force on the foot) with the body rotated by ``rotation`` (…, 3, 3) body→world
    (identity when None): ``τ = Jᵀ(q) · (−Rᵀ f)``."""
    f = np.asarray(force, dtype=float)
    if rotation is not None:
        f = np.einsum("...ji,...j->...i", np.asarray(rotation, dtype=float), f)
    return np.einsum("...ji,...j->...i", foot_jacobian(leg, q), -f)


def joint_speeds(leg: Leg, q, velocity) -> np.ndarray:
    """(…, 3) joint speeds, rad/s, moving the foot at ``velocity`` (…, 3) m/s relative to the
    hip in the base frame: ``q̇ = J(q)⁻¹ v`` (least squares where ``J`` is singular)."""
    J = foot_jacobian(leg, q)
    return np.einsum("...ij,...j->...i", np.linalg.pinv(J), np.asarray(velocity, dtype=float))
