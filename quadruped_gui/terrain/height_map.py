"""The terrain's interface: a height map ``h(x, y)`` with its gradient and Hessian, and what
follows from them (normal, tangents, slope), after towr's ``HeightMap`` (numpy only).

Points are given as two arrays ``x``, ``y`` of one shape S (world frame, m), usually (N,);
the answers have shape S (heights, m), S + (2,) (gradients ``[h_x, h_y]``), S + (2, 2)
(Hessians), S + (3,) (unit vectors, world frame). The concrete terrain is
``terrain.Terrain``, a sum of features (``features``); a constraint asks this interface,
never a feature.

The edge blend (docs/formats.md, "Terrain"): a feature's sharp jump at signed distance ``d``
from its edge becomes ``step(d)``, the quintic smoothstep ``s(t) = 6t⁵ − 15t⁴ + 10t³`` of
``t = d/e + 1/2`` clipped to [0, 1], ``e`` the edge smoothing (total width, m); a kink (a jump
of the slope) becomes ``ramp(d) = ∫ step``, which is ``max(d, 0)`` for ``|d| ≥ e/2``. Both are
C² (the Hessian exists everywhere) and exact farther than ``e/2`` from the edge.
"""

from __future__ import annotations

import numpy as np


def step(d: np.ndarray, e: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The blended unit step at signed distance ``d`` (m) for smoothing width ``e`` (m):
    (value, d/dd, d²/dd²), each the shape of ``d``. ``e = 0`` is the sharp step, 1 for d ≥ 0."""
    d = np.asarray(d, dtype=float)
    if e <= 0.0:
        zero = np.zeros_like(d)
        return (d >= 0.0).astype(float), zero, zero.copy()
    t = np.clip(d / e + 0.5, 0.0, 1.0)
    value = t * t * t * (t * (6.0 * t - 15.0) + 10.0)
    first = 30.0 * t * t * (1.0 - t) ** 2 / e
    second = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t) / (e * e)
    return value, first, second


def step3(d: np.ndarray, e: float) -> np.ndarray:
    """The third derivative of ``step`` in ``d`` (zero for the sharp step): for the
    derivatives of the slope and of the normal (``HeightMap.third``)."""
    d = np.asarray(d, dtype=float)
    if e <= 0.0:
        return np.zeros_like(d)
    t = np.clip(d / e + 0.5, 0.0, 1.0)
    inside = (d > -0.5 * e) & (d < 0.5 * e)
    return np.where(inside, 60.0 * (1.0 - 6.0 * t + 6.0 * t * t) / e ** 3, 0.0)


def window3(v: np.ndarray, lo: float, hi: float, e: float) -> np.ndarray:
    """The third derivative of ``window`` in ``v``."""
    v = np.asarray(v, dtype=float)
    return step3(v - lo, e) - step3(v - hi, e)


def ramp(d: np.ndarray, e: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The blended kink ``max(d, 0)``: the integral of ``step`` from −∞ to ``d``, so exactly 0
    for d ≤ −e/2 and d for d ≥ e/2 (m): (value, d/dd, d²/dd²)."""
    d = np.asarray(d, dtype=float)
    if e <= 0.0:
        zero = np.zeros_like(d)
        return np.maximum(d, 0.0), (d >= 0.0).astype(float), zero
    t = np.clip(d / e + 0.5, 0.0, 1.0)
    inside = e * t ** 4 * (t * (t - 3.0) + 2.5)           # e ∫₀ᵗ s, = e/2 at t = 1
    value = np.where(d >= 0.5 * e, d, inside)
    first, second, _ = step(d, e)
    return value, first, second


def window(v: np.ndarray, lo: float, hi: float, e: float):
    """The blended indicator of ``[lo, hi)``: ``step(v − lo) − step(v − hi)`` with its first
    and second derivatives in ``v``."""
    a, a1, a2 = step(np.asarray(v, dtype=float) - lo, e)
    b, b1, b2 = step(np.asarray(v, dtype=float) - hi, e)
    return a - b, a1 - b1, a2 - b2


def _unit_and_jacobian(m: np.ndarray, dm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``m/|m|`` (S + (3,)) and its Jacobian ``(I − n nᵀ) dm / |m|`` (S + (3, 2)) from
    ``m`` and ``dm = ∂m/∂(x, y)``."""
    norm = np.linalg.norm(m, axis=-1)
    n = m / norm[..., None]
    proj = np.eye(3) - n[..., :, None] * n[..., None, :]
    return n, proj @ dm / norm[..., None, None]


class HeightMap:
    """A terrain height ``z = h(x, y)`` (world frame, m) and its first two derivatives.

    A subclass implements ``evaluate``; everything else derives from it. Normal
    ``n = (−h_x, −h_y, 1)/|·|``; tangents ``t1 ∝ (1, 0, h_x)``, ``t2 ∝ (0, 1, h_y)`` (towr's, unit
    length, not orthogonal to each other on a twisted surface); slope ``atan |∇h|``.
    """

    def evaluate(self, x, y, order: int = 2):
        """(h S, ∇h S + (2,), ∇²h S + (2, 2)) at the points; the derivatives beyond ``order``
        are None."""
        raise NotImplementedError

    def third(self, x, y) -> np.ndarray:
        """S + (2, 2, 2): the third derivatives ``∂³h/∂x_i∂x_j∂x_k`` (for the derivatives
        of the slope and of the normal in the optimiser's terrain rows)."""
        raise NotImplementedError

    def gaps_at(self, x, y) -> np.ndarray:
        """S ints: for each point the index of the gap it lies in, −1 for none."""
        return np.full(np.broadcast(np.asarray(x), np.asarray(y)).shape, -1)

    # ---- derived

    def height(self, x, y) -> np.ndarray:
        return self.evaluate(x, y, order=0)[0]

    def gradient(self, x, y) -> np.ndarray:
        return self.evaluate(x, y, order=1)[1]

    def hessian(self, x, y) -> np.ndarray:
        return self.evaluate(x, y, order=2)[2]

    def in_gap(self, x, y) -> np.ndarray:
        """S booleans: the point lies over a gap (where no foot can stand)."""
        return self.gaps_at(x, y) >= 0

    def slope_deg(self, x, y) -> np.ndarray:
        """S: the angle between the surface and the horizontal, degrees."""
        return np.degrees(np.arctan(np.linalg.norm(self.gradient(x, y), axis=-1)))

    def normal(self, x, y) -> np.ndarray:
        """S + (3,): the unit upward surface normal."""
        g = self.gradient(x, y)
        m = np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], axis=-1)
        return m / np.linalg.norm(m, axis=-1)[..., None]

    def normal_jacobian(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(n S + (3,), ∂n/∂(x, y) S + (3, 2))."""
        _, g, hess = self.evaluate(x, y, order=2)
        m = np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], axis=-1)
        dm = np.concatenate([-hess, np.zeros(g.shape[:-1] + (1, 2))], axis=-2)
        return _unit_and_jacobian(m, dm)

    def tangents(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(t1, t2), each S + (3,): unit tangents ∝ (1, 0, h_x) and (0, 1, h_y)."""
        return tuple(t for t, _ in self.tangents_jacobian(x, y, order=1))

    def tangents_jacobian(self, x, y, order: int = 2):
        """((t1, ∂t1/∂(x, y)), (t2, ∂t2/∂(x, y))): S + (3,) and S + (3, 2) (None for
        ``order`` < 2)."""
        _, g, hess = self.evaluate(x, y, order=max(order, 1))
        shape = g.shape[:-1]
        out = []
        for i in range(2):
            m = np.zeros(shape + (3,))
            m[..., i] = 1.0
            m[..., 2] = g[..., i]
            if order < 2:
                out.append((m / np.linalg.norm(m, axis=-1)[..., None], None))
                continue
            dm = np.zeros(shape + (3, 2))
            dm[..., 2, :] = hess[..., i, :]
            out.append(_unit_and_jacobian(m, dm))
        return tuple(out)
