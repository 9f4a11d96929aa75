"""The terrain written as a sum of edge terms, for the solver's terrain rows (numpy only).

Every feature but a gap is a sum of terms ``coef · φ(a − at) · w(b; lo, hi)`` in a frame of
its direction (``a = c x + s y`` along, ``b = −s x + c y`` across, absolute): ``φ`` the
blended unit step (a jump of ``coef`` m) or the blended kink (a jump of the slope by ``coef``),
``w`` the blended window across (docs/formats.md, "Terrain"). A box is two steps, stairs
``count + 1`` steps, a ramp two kinks and a step. Terms on the same line with the same window
are summed (``terms``): the drop at the top of a flight of stairs and the rise of the landing
placed there cancel, as they do in the height.

Two things are built from the terms:

* ``Envelope``: a surface at or above the solid terrain everywhere whose edges are blended
  over a wider width ``e′`` (so ``e²/e′²`` of the curvature). A rising step's blend is moved
  before its edge and a falling one's after it, so that each ends where the sharp blend ends,
  and a kink of falling slope is moved after its corner by ``(e′ − e)/2``; each term is then
  at or above the term it replaces (docs/decisions/terrain-iterations.md). The swing rows
  keep the feet above it: above the envelope is above the terrain.
* ``edge_zones``: the strips about each step edge whose blend is steeper than the stance
  slope limit (widened by a margin), where no foothold may be (``StanceEdge``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..terrain import Box, Gap, Ramp, Stairs, Terrain
from ..terrain.height_map import HeightMap, ramp, step, window

#: 30 t²(1 − t)² at t = ½: the steepest slope of a blended step of height H is 1.875 H / e
_STEEPEST = 1.875


@dataclass(frozen=True)
class Term:
    """``coef · φ(a − at) · w(b; lo, hi)``; ``kind``: "step" or "kink"."""

    c: float
    s: float
    at: float
    lo: float
    hi: float
    kind: str
    coef: float

    def along(self, x, y):
        return self.c * x + self.s * y - self.at, -self.s * x + self.c * y


def _feature_terms(f) -> list[Term]:
    c, s = f._axes()
    ox, oy = f.origin
    a0, b0 = c * ox + s * oy, -s * ox + c * oy
    lo, hi = b0 - f.half_width, b0 + f.half_width

    def t(at, kind, coef):
        return Term(c, s, a0 + at, lo, hi, kind, coef)

    if isinstance(f, Box):
        u0, u1 = f.u_extent
        return [t(u0, "step", f.height), t(u1, "step", -f.height)]
    if isinstance(f, Stairs):
        return ([t(i * f.run, "step", f.rise) for i in range(f.count)]
                + [t(f.count * f.run, "step", -f.count * f.rise)])
    if isinstance(f, Ramp):
        slope = f.rise / f.length
        return [t(0.0, "kink", slope), t(f.length, "kink", -slope), t(f.length, "step", -f.rise)]
    raise TypeError(f"no terms for a {type(f).__name__}")


def _gap_terms(f) -> list[Term]:
    """A gap's ``−depth · w(u; 0, length) · w(v)`` as two steps."""
    c, s = f._axes()
    ox, oy = f.origin
    a0, b0 = c * ox + s * oy, -s * ox + c * oy
    lo, hi = b0 - f.half_width, b0 + f.half_width
    return [Term(c, s, a0, lo, hi, "step", -f.depth), Term(c, s, a0 + f.length, lo, hi, "step", f.depth)]


def terms(terrain: Terrain, gaps: bool = False) -> list[Term]:
    """The solid terrain's (gaps left out, unless ``gaps``) terms, those on one line with one
    window summed, the ones summing to zero left out."""
    out: dict = {}
    for f in terrain.features:
        if isinstance(f, Gap):
            if not gaps:
                continue
            parts = _gap_terms(f)
        else:
            parts = _feature_terms(f)
        for t in parts:
            key = tuple(round(v, 9) for v in (t.c, t.s, t.at, t.lo, t.hi)) + (t.kind,)
            out[key] = (t, out[key][1] + t.coef) if key in out else (t, t.coef)
    return [Term(t.c, t.s, t.at, t.lo, t.hi, t.kind, coef) for t, coef in out.values() if abs(coef) > 1e-12]


class TermSum:
    """``h = Σ_j coef_j · φ_j(a_j − at_j − shift_j) · w(b_j; lo_j, hi_j)`` evaluated for all
    terms at once (one array operation per quantity, whatever the number of terms): ``φ``
    blended over ``e_along``, the window over ``e_across``. The terrain's own rows use it with
    both widths the edge smoothing (the same height as ``Terrain.evaluate``, to rounding), the
    swing rows' ``Envelope`` with its wider, moved blends along."""

    def __init__(self, terms_: list[Term], e_along: float, e_across: float, shifts=None):
        n = len(terms_)
        self.n_terms = n
        self.e_along, self.e_across = float(e_along), float(e_across)
        shifts = np.zeros(n) if shifts is None else np.asarray(shifts, float)
        self.c = np.array([t.c for t in terms_], float)
        self.s = np.array([t.s for t in terms_], float)
        self.at = np.array([t.at for t in terms_], float) + shifts
        self.lo = np.array([t.lo for t in terms_], float)
        self.hi = np.array([t.hi for t in terms_], float)
        self.coef = np.array([t.coef for t in terms_], float)
        self.kink = np.array([t.kind == "kink" for t in terms_], bool)
        self.any_kink = bool(self.kink.any())

    def evaluate(self, x, y, third: bool = False):
        """(h S, ∇h S + (2,), ∇²h S + (2, 2)) at the points, and with ``third`` the third
        derivatives S + (2, 2, 2) as a fourth item (by the compiled kernel,
        ``kernels.terms_evaluate``; its numpy reference: ``tests/reference_blocks.py``)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        shape = x.shape
        return self._compiled(x.ravel(), y.ravel(), third, shape)

    def _compiled(self, x, y, third, shape):
        from . import kernels
        N = len(x)
        h, g, H = np.empty(N), np.empty((N, 2)), np.empty((N, 2, 2))
        T = np.empty((N if third else 0, 2, 2, 2))
        kernels.terms_evaluate(np.ascontiguousarray(x), np.ascontiguousarray(y), self.c, self.s, self.at,
                               self.lo, self.hi, self.coef, self.kink, self.e_along, self.e_across, h, g, H, T)
        out = (h.reshape(shape), g.reshape(shape + (2,)), H.reshape(shape + (2, 2)))
        return out + (T.reshape(shape + (2, 2, 2)),) if third else out


class Envelope(HeightMap):
    """A smooth surface at or above the solid terrain (see the module): ``evaluate(x, y)``
    gives its height, gradient and Hessian like ``Terrain.evaluate`` (and ``HeightMap`` the
    rest from it; no gaps: the envelope leaves them out)."""

    def __init__(self, terrain: Terrain, width: float):
        self.e = terrain.edge_smoothing
        self.wide = max(float(width), self.e)
        self.terms = terms(terrain)
        self.edge_smoothing = self.e
        self.sum = TermSum(self.terms, self.wide, self.e, [self._shift(t) for t in self.terms])

    def _shift(self, t: Term) -> float:
        """How far the term's blend moves along ``a`` (its argument is ``a − at − shift``)."""
        delta = 0.5 * (self.wide - self.e)
        if t.kind == "step":
            return -delta if t.coef > 0 else delta
        return 0.0 if t.coef > 0 else delta

    def evaluate(self, x, y, order: int = 2):
        return self.sum.evaluate(x, y)


@dataclass(frozen=True)
class Zone:
    """A strip ``|a − at| < half`` within the window ``[lo, hi]`` across: no foothold there."""

    term: Term
    half: float

    def inside(self, x, y, margin: float = 0.0):
        d, b = self.term.along(np.asarray(x, float), np.asarray(y, float))
        return (np.abs(d) < self.half + margin) & (b > self.term.lo - margin) & (b < self.term.hi + margin)


def edge_zones(terrain: Terrain, max_slope_deg: float, margin: float) -> list[Zone]:
    """The strips about the step edges of the solid terrain whose blend is steeper than
    ``max_slope_deg``: the blend's half width ``e/2`` plus ``margin`` on either side."""
    e = terrain.edge_smoothing
    limit = math.tan(math.radians(max_slope_deg))
    out = []
    for t in terms(terrain):
        if t.kind != "step":
            continue
        if e <= 0.0 or _STEEPEST * abs(t.coef) / e > limit:
            out.append(Zone(t, 0.5 * e + margin))
    return out


def off_zones(zones: list[Zone], xy: np.ndarray, margin: float) -> np.ndarray:
    """Points (N, 2) moved out of every zone (widened by ``margin``) to its nearer side along
    its direction: footholds for a first guess (a few passes, for zones close together)."""
    xy = np.array(xy, float)
    for _ in range(3):
        moved = False
        for z in zones:
            inside = z.inside(xy[:, 0], xy[:, 1], margin)
            if not inside.any():
                continue
            d, _ = z.term.along(xy[:, 0], xy[:, 1])
            to = np.where(d < 0.0, -(z.half + margin), z.half + margin)
            du = np.where(inside, to - d, 0.0)
            xy[:, 0] += du * z.term.c
            xy[:, 1] += du * z.term.s
            moved = True
        if not moved:
            break
    return xy
