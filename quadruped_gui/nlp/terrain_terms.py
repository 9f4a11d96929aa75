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
from ..terrain.height_map import ramp, step, window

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


def terms(terrain: Terrain) -> list[Term]:
    """The solid terrain's (gaps left out) terms, those on one line with one window summed,
    the ones summing to zero left out."""
    out: dict = {}
    for f in terrain.features:
        if isinstance(f, Gap):
            continue
        for t in _feature_terms(f):
            key = tuple(round(v, 9) for v in (t.c, t.s, t.at, t.lo, t.hi)) + (t.kind,)
            out[key] = (t, out[key][1] + t.coef) if key in out else (t, t.coef)
    return [Term(t.c, t.s, t.at, t.lo, t.hi, t.kind, coef) for t, coef in out.values() if abs(coef) > 1e-12]


class Envelope:
    """A smooth surface at or above the solid terrain (see the module): ``evaluate(x, y)``
    gives its height, gradient and Hessian like ``Terrain.evaluate``."""

    def __init__(self, terrain: Terrain, width: float):
        self.e = terrain.edge_smoothing
        self.wide = max(float(width), self.e)
        self.terms = terms(terrain)
        self.edge_smoothing = self.e

    def _shift(self, t: Term) -> float:
        """How far the term's blend moves along ``a`` (its argument is ``a − at − shift``)."""
        delta = 0.5 * (self.wide - self.e)
        if t.kind == "step":
            return -delta if t.coef > 0 else delta
        return 0.0 if t.coef > 0 else delta

    def evaluate(self, x, y, order: int = 2):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        h = np.zeros(x.shape)
        gx, gy = np.zeros(x.shape), np.zeros(x.shape)
        hxx, hxy, hyy = np.zeros(x.shape), np.zeros(x.shape), np.zeros(x.shape)
        for t in self.terms:
            d, b = t.along(x, y)
            phi, phi1, phi2 = (step if t.kind == "step" else ramp)(d - self._shift(t), self.wide)
            w, w1, w2 = window(b, t.lo, t.hi, self.e)
            h += t.coef * phi * w
            ga, gb = t.coef * phi1 * w, t.coef * phi * w1
            haa, hab, hbb = t.coef * phi2 * w, t.coef * phi1 * w1, t.coef * phi * w2
            c, s = t.c, t.s
            gx += c * ga - s * gb
            gy += s * ga + c * gb
            hxx += c * c * haa - 2.0 * c * s * hab + s * s * hbb
            hxy += c * s * (haa - hbb) + (c * c - s * s) * hab
            hyy += s * s * haa + 2.0 * c * s * hab + c * c * hbb
        g = np.stack([gx, gy], axis=-1)
        H = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -2)
        return h, g, H

    def height(self, x, y):
        return self.evaluate(x, y)[0]

    def gradient(self, x, y):
        return self.evaluate(x, y)[1]

    def hessian(self, x, y):
        return self.evaluate(x, y)[2]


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
