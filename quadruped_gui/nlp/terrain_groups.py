"""The terrain rows of the NLP (docs/problem.md, "Terrain"): the flat-ground rules in their
terrain forms, for a scenario whose ``terrain`` has features (flat scenarios build none of
these, so their problem is the one they always had).

* ``TerrainContact``: a foot in stance on the surface, ``p_z − h(p_x, p_y) = 0`` (replacing
  the bound z = 0), every knot of a contact run whose feet are free;
* ``StanceSlope``: ``|∇h|² ≤ tan² θ_max`` at each stance foothold (``max_stance_slope_deg``),
  one row per contact run (its foothold does not move);
* ``StanceGap``: no foothold over a gap's strip or its blended rim, per gap and contact
  run, a row that pushes a foot out of the gap along its length (see the class);
* ``StanceEdge``: no foothold on the blend of a step edge too steep to stand on, per
  edge and contact run, a row that pushes a foot off the edge to its nearer side;
* ``SwingClearance``: ``p_z − h(p_x, p_y) ≥ c`` at every free swing knot (c =
  ``swing_clearance``, and at least ``swing_height`` at each swing's middle knot) and at
  ``N_SAMPLES`` interior points of the straight segment between consecutive knots of a
  swing (c = ``swing_clearance`` between two free swing knots, 0 from or to a stance knot
  or the fixed start or goal feet), a segment's samples one row (their smooth minimum);
* ``TerrainFriction``: the pyramid on the normal n with towr's tangents t1, t2 at the
  foothold: ``0 ≤ f·n ≤ force limit``, ``±f·t_i − μ f·n ≤ 0`` (replacing ``Friction``).

The values come from the terrain's height map (``terrain.HeightMap``: height, gradient,
Hessian and third derivatives, all analytic), evaluated by the terrain's edge terms all
at once (``terrain_terms.TermSum``, a compiled kernel, as is the friction frame:
``frame_from``); the blocks are numpy.  ``place_feet`` puts a plan's feet on the terrain (the initial
guess and the warm start).
"""

from __future__ import annotations

import numpy as np

from ..schedule.reach import feature_name, feature_under  # noqa: F401  (for diagnose)
from ..srbd import FEET, FEET0, N_LEGS
from ..terrain import Gap, Terrain
from ..terrain.height_map import window
from .groups import Group
from .sparse import INF, Block, Layout
from .terrain_terms import Envelope, TermSum, edge_zones, off_zones, terms

#: interior points sampled on the segment between consecutive knots of a swing
N_SAMPLES = 4
#: the width (m) over which the swing rows' surface (``terrain_terms.Envelope``) blends the
#: edges: the terrain's own ``edge_smoothing`` if wider (docs/decisions/terrain-iterations.md)
SWING_EDGE_WIDTH = 0.1
#: how much higher (m) than the segments between them the swing rows hold the feet at the
#: knots, so that on even ground the segment rows are not active with the knot rows that
#: imply them (docs/decisions/terrain-iterations.md)
SWING_KNOT_MARGIN = 0.005
#: how far (m) beyond its blend a step edge too steep to stand on keeps the footholds
#: (``StanceEdge``)
EDGE_MARGIN = 0.01
_TANH1 = float(np.tanh(1.0))
#: what the swing rows give the Hessian of the Lagrangian: "exact", "convex" (each row's
#: 2 × 2 block with its negative eigenvalue dropped) or "none"
#: (docs/decisions/terrain-iterations.md)
SWING_HESSIAN = "convex"
#: how the swing rows hold a segment's ``N_SAMPLES`` points: "softmin" (one row per
#: segment, the smooth minimum of their clearances) or "samples" (a row per point)
#: (docs/decisions/terrain-iterations.md)
SWING_SEGMENTS = "softmin"
#: the sharpness β (1/m) of that smooth minimum: it lies within log(N_SAMPLES)/β below the
#: samples' least clearance
SWING_SOFTMIN_BETA = 250.0


def convex_part(m: np.ndarray) -> np.ndarray:
    """Symmetric (N, 2, 2) blocks with their negative eigenvalues set to zero, in closed
    form: with eigenvalues λ₋ ≤ λ₊, the block itself if λ₋ ≥ 0, zero if λ₊ ≤ 0, else
    ``λ₊ (M − λ₋ I) / (λ₊ − λ₋)`` (the projection on the positive eigenvector)."""
    a, b, c = m[:, 0, 0], m[:, 0, 1], m[:, 1, 1]
    mean = 0.5 * (a + c)
    r = np.hypot(0.5 * (a - c), b)
    lo, hi = mean - r, mean + r
    split = (lo < 0.0) & (hi > 0.0)
    f = np.where(split, hi / np.where(split, 2.0 * r, 1.0), 0.0)
    out = f[:, None, None] * m
    out[:, 0, 0] -= f * lo
    out[:, 1, 1] -= f * lo
    keep = lo >= 0.0
    out[keep] = m[keep]
    return out


def gap_terrain(terrain: Terrain) -> Terrain:
    """The gaps of ``terrain`` alone (the same edge smoothing)."""
    return Terrain(terrain.edge_smoothing, tuple(f for f in terrain.features if isinstance(f, Gap)))


def solid_terrain(terrain: Terrain) -> Terrain:
    """``terrain`` without its gaps: the ground a swing foot or the body passes over."""
    return Terrain(terrain.edge_smoothing, tuple(f for f in terrain.features if not isinstance(f, Gap)))


def frame(terrain: Terrain, x, y):
    """At points (N,): ``[n, t1, t2]`` (N, 3, 3), their derivatives (N, 3, 3, 2) and
    second derivatives (N, 3, 3, 2, 2) in (x, y)."""
    _, g, hess = terrain.evaluate(x, y, order=2)
    return frame_from(g, hess, terrain.third(x, y))


def frame_from(g, hess, third):
    """``frame`` from the height's gradient (N, 2), Hessian (N, 2, 2) and third derivatives
    (N, 2, 2, 2): the three unit vectors ``n ∝ (−h_x, −h_y, 1)``, ``t1 ∝ (1, 0, h_x)``,
    ``t2 ∝ (0, 1, h_y)`` and their derivatives, by the compiled kernel (``kernels.frame_from``;
    its numpy reference: ``tests/reference_blocks.py``)."""
    from . import kernels
    N = len(g)
    out = np.empty((N, 3, 3)), np.empty((N, 3, 3, 2)), np.empty((N, 3, 3, 2, 2))
    kernels.frame_from(np.ascontiguousarray(g), np.ascontiguousarray(hess), np.ascontiguousarray(third), *out)
    return out


def _stance_knots(contact: np.ndarray):
    """(k, i) of every stance knot with a free foot (not the first or last knot)."""
    K = len(contact)
    k, i = np.nonzero(contact)
    keep = (k > 0) & (k < K - 1)
    return k[keep], i[keep]


def _run_knots(contact: np.ndarray):
    """(k, i): one free knot per contact run (its first free one); runs on the first or
    last knot hold the fixed start or goal feet and are left out."""
    K = len(contact)
    ks, legs = [], []
    for i in range(N_LEGS):
        c = contact[:, i]
        k = 0
        while k < K:
            if not c[k]:
                k += 1
                continue
            e = k
            while e + 1 < K and c[e + 1]:
                e += 1
            if k > 0 and e < K - 1:
                ks.append(k)
                legs.append(i)
            k = e + 1
    order = np.lexsort((legs, ks))
    return np.array(ks, int)[order], np.array(legs, int)[order]


class Evaluated:
    """A terrain whose height with its gradient and Hessian, its third derivatives and its
    ``frame`` are computed once per set of points: IPOPT asks a group's values, Jacobian
    and Hessian at the same iterate, and each would evaluate the features again. One slot
    per quantity (the last points asked); any other attribute is the terrain's."""

    def __init__(self, terrain: Terrain):
        self.terrain = terrain
        self._last = {}

    def __getattr__(self, name):
        return getattr(self.__dict__["terrain"], name)

    def _get(self, what, x, y, compute):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        key = (x.shape, x.tobytes(), y.tobytes())
        hit = self._last.get(what)
        if hit is None or hit[0] != key:
            hit = self._last[what] = (key, compute(x, y))
        return hit[1]

    def evaluate(self, x, y, order: int = 2):
        return self._get("evaluate", x, y, lambda a, b: self.terrain.evaluate(a, b, order=2))

    def height(self, x, y):
        return self.evaluate(x, y)[0]

    def gradient(self, x, y):
        return self.evaluate(x, y)[1]

    def hessian(self, x, y):
        return self.evaluate(x, y)[2]

    def third(self, x, y):
        return self._get("third", x, y, self.terrain.third)

    def frame(self, x, y):
        return self._get("frame", x, y, lambda a, b: frame(self, a, b))


def _frame(terrain, x, y):
    """``frame`` through the terrain's cache when it has one (``Evaluated``)."""
    return terrain.frame(x, y) if isinstance(terrain, Evaluated) else frame(terrain, x, y)


class FeetCache:
    """The terrain at every foot of every knot (K × 4 points), computed once per iterate
    and shared by the stance rows (contact, slope, friction): IPOPT asks their values,
    Jacobians and Hessians at the same point, and evaluating the terrain once for all
    feet costs about what evaluating it for one group's feet does. The height and its
    derivatives come from the terrain's edge terms, all at once (``terrain_terms.TermSum``:
    the same numbers as ``Terrain.evaluate`` and ``third`` to rounding). ``at(xs, what)``:
    ``"evaluate"`` (h, ∇h, ∇²h), ``"third"`` (the third derivatives,) or ``"frame"``
    (``frame``'s three arrays), each shaped (K, 4, …)."""

    def __init__(self, terrain: Terrain):
        self.terrain = terrain
        self.edge_smoothing = terrain.edge_smoothing
        self.sum = TermSum(terms(terrain, gaps=True), terrain.edge_smoothing, terrain.edge_smoothing)
        self._key = None
        self._done: dict = {}

    def at(self, xs, what: str):
        feet = np.ascontiguousarray(xs[:, FEET]).reshape(-1, N_LEGS, 3)
        key = (feet.shape, feet[..., :2].tobytes())
        if key != self._key:
            self._key, self._done = key, {}
        if what not in self._done:
            x, y = feet[..., 0].ravel(), feet[..., 1].ravel()
            if what in ("evaluate", "third"):
                h, g, hess, third = self.sum.evaluate(x, y, third=True)
                shape = feet.shape[:2]
                self._done["evaluate"] = (h.reshape(shape), g.reshape(shape + (2,)), hess.reshape(shape + (2, 2)))
                self._done["third"] = (third.reshape(shape + (2, 2, 2)),)
            else:
                _, g, hess = (a.reshape((-1,) + a.shape[2:]) for a in self.at(xs, "evaluate"))
                third = self.at(xs, "third")[0].reshape(-1, 2, 2, 2)
                out = frame_from(g, hess, third)
                self._done[what] = tuple(a.reshape(feet.shape[:2] + a.shape[1:]) for a in out)
        return self._done[what]


def _at(terrain, xs, k, i, what: str):
    """The terrain's ``what`` (see ``FeetCache.at``) at the feet ``(k, i)`` of ``xs``."""
    if isinstance(terrain, FeetCache):
        return tuple(a[k, i] for a in terrain.at(xs, what))
    p = xs[:, FEET].reshape(-1, N_LEGS, 3)[k, i]
    if what == "evaluate":
        return terrain.evaluate(p[:, 0], p[:, 1], order=2)
    if what == "third":
        return (terrain.third(p[:, 0], p[:, 1]),)
    return _frame(terrain, p[:, 0], p[:, 1])


class _PointRows(Group):
    """Rows ``c · (p_z − h(p_x, p_y))``-like on one foot per row: shared set-up."""

    def _feet(self, xs):
        return xs[:, FEET].reshape(-1, N_LEGS, 3)[self.k, self.i]

    def locate(self, row):
        return int(self.k[row]), int(self.i[row]), "m"

    def row_keys(self):
        return self.k.copy(), self.i.copy()


class _FootholdRows(_PointRows):
    """Rows of a function of a foothold's (x, y) alone, ``_parts(xs, order)`` giving its
    values (n,), gradients (n, 2) and Hessians (n, 2, 2) (those up to ``order``)."""

    def values(self, xs, us):
        return self._parts(xs, 0)[0]

    def jac_parts(self, xs, us):
        return {"xy": self._parts(xs, 1)[1][:, None, :]}

    def hess_parts(self, xs, us, lam):
        return {"xy": lam[:, None, None] * self._parts(xs, 2)[2]}


class TerrainContact(_PointRows):
    """``p_z − h(p_x, p_y) = 0`` for every stance knot k (free feet) and leg i."""

    name = "terrain_contact"

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain):
        super().__init__()
        self.terrain = terrain
        self.k, self.i = _stance_knots(contact)
        self.n = len(self.k)
        col = lay.x(self.k, FEET0) + 3 * self.i
        self.jac = {"foot": Block(np.arange(self.n), col, 1, 3)}
        self.hess = {"xy": Block(col, col, 2, 2, "lower")}

    def values(self, xs, us):
        p = self._feet(xs)
        return p[:, 2] - _at(self.terrain, xs, self.k, self.i, "evaluate")[0]

    def jac_parts(self, xs, us):
        g = _at(self.terrain, xs, self.k, self.i, "evaluate")[1]
        return {"foot": np.concatenate([-g, np.ones((self.n, 1))], axis=1)[:, None, :]}

    def hess_parts(self, xs, us, lam):
        return {"xy": -lam[:, None, None] * _at(self.terrain, xs, self.k, self.i, "evaluate")[2]}


class StanceSlope(_PointRows):
    """``h_x² + h_y² ≤ tan² θ_max`` at one knot of every contact run (its foothold)."""

    name = "stance_slope"

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain, max_slope_deg: float):
        super().__init__()
        self.terrain = terrain
        self.limit = float(np.tan(np.radians(max_slope_deg)) ** 2)
        self.k, self.i = _run_knots(contact)
        self.n = len(self.k)
        col = lay.x(self.k, FEET0) + 3 * self.i
        self.jac = {"xy": Block(np.arange(self.n), col, 1, 2)}
        self.hess = {"xy": Block(col, col, 2, 2, "lower")}

    def bounds(self):
        return np.full(self.n, -INF), np.full(self.n, self.limit)

    def locate(self, row):
        return int(self.k[row]), int(self.i[row]), ""

    def values(self, xs, us):
        g = _at(self.terrain, xs, self.k, self.i, "evaluate")[1]
        return (g * g).sum(axis=1)

    def jac_parts(self, xs, us):
        _, g, hess = _at(self.terrain, xs, self.k, self.i, "evaluate")
        return {"xy": 2.0 * np.einsum("nab,na->nb", hess, g)[:, None, :]}

    def hess_parts(self, xs, us, lam):
        _, g, hess = _at(self.terrain, xs, self.k, self.i, "evaluate")
        third = _at(self.terrain, xs, self.k, self.i, "third")[0]
        h = np.einsum("nka,nkb->nab", hess, hess) + np.einsum("nk,nkab->nab", g, third)
        return {"xy": 2.0 * lam[:, None, None] * h}


class StanceGap(_FootholdRows):
    """For every gap and one knot of every contact run, in the gap's frame (u along it from
    its start, v across; length L, half width b, centre c = L/2, margin m = edge_smoothing/2)::

        w(v) · ((L/2 + m)² − (u − c)²) ≤ 0

    with ``w`` the gap's blended band across: a foothold over the gap's strip (widened by the
    margin, where the rim is blended) is refused, and the row's gradient points out of the
    gap along its length wherever the foot is in it (the gap's floor itself is flat)."""

    name = "stance_gap"

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain):
        super().__init__()
        self.terrain = terrain
        self.gaps = [(j, f) for j, f in enumerate(terrain.features) if isinstance(f, Gap)]
        k, i = _run_knots(contact)
        G = len(self.gaps)
        self.k, self.i = np.repeat(k, G), np.repeat(i, G)
        self.gap = np.tile(np.arange(G), len(k))
        self.n = len(self.k)
        col = lay.x(self.k, FEET0) + 3 * self.i
        self.jac = {"xy": Block(np.arange(self.n), col, 1, 2)}
        self.hess = {"xy": Block(col, col, 2, 2, "lower")}

    def bounds(self):
        return np.full(self.n, -INF), np.zeros(self.n)

    def feature(self, row: int) -> int:
        """The index (in ``terrain.features``) of the gap of row ``row``."""
        return self.gaps[self.gap[row]][0]

    def _parts(self, xs, order):
        p = self._feet(xs)
        val = np.zeros(self.n)
        grad = np.zeros((self.n, 2))
        hess = np.zeros((self.n, 2, 2))
        m = 0.5 * self.terrain.edge_smoothing
        for g, (_, f) in enumerate(self.gaps):
            r = self.gap == g
            u, v = f.local(p[r, 0], p[r, 1])
            w, w1, w2 = window(v, -f.half_width, f.half_width, self.terrain.edge_smoothing)
            du = u - 0.5 * f.length
            q, q1 = (0.5 * f.length + m) ** 2 - du * du, -2.0 * du
            val[r] = w * q
            if order < 1:
                continue
            c, s = f._axes()
            jac = np.array([[c, s], [-s, c]])
            grad[r] = np.stack([w * q1, w1 * q], axis=-1) @ jac
            if order < 2:
                continue
            local = np.stack([np.stack([-2.0 * w, w1 * q1], -1), np.stack([w1 * q1, w2 * q], -1)], -2)
            hess[r] = jac.T @ local @ jac
        return val, grad, hess

    def row_keys(self):
        return self.k.copy(), (len(self.gaps) * self.i + self.gap)

    def locate(self, row):
        return int(self.k[row]), int(self.i[row]), "m²"


class StanceEdge(_FootholdRows):
    """For every step edge too steep to stand on (``terrain_terms.edge_zones``: its strip
    ``|d| < half``, half = edge_smoothing/2 + ``EDGE_MARGIN``, d the distance along the
    edge's direction, b across) and one knot of every contact run::

        w(b) · (1 − tanh²(d / half) / tanh²(1)) ≤ 0

    with ``w`` the edge's blended window across: no foothold on an edge's blend, where the
    normal turns and the height bends most, and the row's gradient points out of the strip
    to the nearer side wherever the foot is in it (the slope limit alone is flat outside the
    steep part, so it let the feet slide onto the edge's rounded lip). The row is bounded
    (−0.72 far from the edge): a quadratic in d grew to thousands for a foothold a metre
    away and cost iterations although it was never active."""

    name = "stance_edge"

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain, zones):
        super().__init__()
        self.e = terrain.edge_smoothing
        self.zones = list(zones)
        k, i = _run_knots(contact)
        Z = len(self.zones)
        self.k, self.i = np.repeat(k, Z), np.repeat(i, Z)
        self.zone = np.tile(np.arange(Z), len(k))
        self.n = len(self.k)
        # each row's edge: (c, s, at, lo, hi, half)
        self._per_row = tuple(np.array([getattr(q.term, a) if a != "half" else q.half for q in self.zones]
                                       + [0.0])[self.zone] for a in ("c", "s", "at", "lo", "hi", "half"))
        col = lay.x(self.k, FEET0) + 3 * self.i
        self.jac = {"xy": Block(np.arange(self.n), col, 1, 2)}
        self.hess = {"xy": Block(col, col, 2, 2, "lower")}

    def bounds(self):
        return np.full(self.n, -INF), np.zeros(self.n)

    def _parts(self, xs, order):
        p = self._feet(xs)
        key = p[:, :2].tobytes()
        if getattr(self, "_last", (None,))[0] == key:
            return self._last[1]
        c, sn, at, lo, hi, half = self._per_row  # every row at once
        x, y = p[:, 0], p[:, 1]
        d, b = c * x + sn * y - at, -sn * x + c * y
        w, w1, w2 = window(b, lo, hi, self.e)
        t = np.tanh(d / half)
        sech2 = 1.0 - t * t
        k = 1.0 / _TANH1 ** 2
        q = 1.0 - k * t * t
        q1 = -2.0 * k * t * sech2 / half
        q2 = -2.0 * k * (sech2 * sech2 - 2.0 * t * t * sech2) / half ** 2
        val = w * q
        ga, gb = w * q1, w1 * q
        grad = np.stack([c * ga - sn * gb, sn * ga + c * gb], axis=-1)
        haa, hab, hbb = w * q2, w1 * q1, w2 * q
        hxx = c * c * haa - 2.0 * c * sn * hab + sn * sn * hbb
        hxy = c * sn * (haa - hbb) + (c * c - sn * sn) * hab
        hyy = sn * sn * haa + 2.0 * c * sn * hab + c * c * hbb
        hess = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -2)
        self._last = (key, (val, grad, hess))
        return val, grad, hess

    def row_keys(self):
        return self.k.copy(), (len(self.zones) * self.i + self.zone)

    def locate(self, row):
        return int(self.k[row]), int(self.i[row]), ""


def swing_rows(contact: np.ndarray, clearance: float, swing_height: float = 0.0):
    """The clearance rows of a gait: knot rows ``(k, i, c)`` (free swing knots) and
    segment rows ``(k, i, s, c)`` (interior points ``s = j/(N_SAMPLES+1)`` of the segment
    from knot k to k+1 of a foot in swing at either end)."""
    K = len(contact)
    knot = []
    for i in range(N_LEGS):
        k = 0
        while k < K:
            if contact[k, i]:
                k += 1
                continue
            e = k
            while e + 1 < K and not contact[e + 1, i]:
                e += 1
            free = [j for j in range(k, e + 1) if 0 < j < K - 1]
            mid = (max(k, 1) + min(e, K - 2)) // 2
            for j in free:
                knot.append((j, i, max(clearance, swing_height) if j == mid else clearance))
            k = e + 1
    seg = []
    for k in range(K - 1):
        for i in range(N_LEGS):
            if contact[k, i] and contact[k + 1, i]:
                continue
            # (the first and last knots hold the fixed start and goal feet, on the ground)
            both_swing = not contact[k, i] and not contact[k + 1, i] and k > 0 and k + 1 < K - 1
            c = clearance if both_swing else 0.0
            for j in range(1, N_SAMPLES + 1):
                seg.append((k, i, j / (N_SAMPLES + 1), c))
    knot.sort()
    return knot, seg


class SwingClearance(Group):
    """``p_z − h(p_x, p_y) ≥ c`` for swing feet at the knots and between them (``swing_rows``).

    With ``SWING_SEGMENTS = "softmin"`` (the solve's) the ``N_SAMPLES`` points of a segment
    are one row: the smooth minimum of their clearances, ``m − log Σ_j exp(−β (x_j − m)) / β``
    (``m = min_j x_j``, β = ``SWING_SOFTMIN_BETA``), which is below every sample's clearance,
    so the row at its bound keeps every sample above it (by up to ``log N / β`` more). One row
    instead of ``N_SAMPLES`` makes IPOPT's linear systems smaller (docs/decisions/
    terrain-iterations.md); ``"samples"`` keeps one row per sample."""

    name = "swing_clearance"

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain, clearance: float,
                 swing_height: float = 0.0, segments: str | None = None):
        super().__init__()
        self.terrain = terrain
        self.softmin = (segments or SWING_SEGMENTS) == "softmin"
        knot, seg = swing_rows(contact, clearance, swing_height)
        if self.softmin:  # one row per segment: its samples' clearances combined
            seg = seg[::N_SAMPLES]
        self.kk = np.array([r[0] for r in knot], int)
        self.ki = np.array([r[1] for r in knot], int)
        self.sk = np.array([r[0] for r in seg], int)
        self.si = np.array([r[1] for r in seg], int)
        self.s = np.array([r[2] for r in seg], float)
        self.samples = np.arange(1, N_SAMPLES + 1) / (N_SAMPLES + 1)
        self.lower = np.array([r[2] + SWING_KNOT_MARGIN for r in knot] + [r[3] for r in seg], float)
        nk, ns = len(knot), len(seg)
        self.nk = nk
        self.n = nk + ns
        ck = lay.x(self.kk, FEET0) + 3 * self.ki
        c0 = lay.x(self.sk, FEET0) + 3 * self.si
        c1 = lay.x(self.sk + 1, FEET0) + 3 * self.si
        rk, rs = np.arange(nk), nk + np.arange(ns)
        self.jac = {"knot": Block(rk, ck, 1, 3), "seg0": Block(rs, c0, 1, 3), "seg1": Block(rs, c1, 1, 3)}
        w = 3 if self.softmin else 2  # (the smooth minimum's curvature reaches the feet's z)
        self.hess = {"knot": Block(ck, ck, 2, 2, "lower"), "seg00": Block(c0, c0, w, w, "lower"),
                     "seg11": Block(c1, c1, w, w, "lower"), "seg10": Block(c1, c0, w, w)}

    def bounds(self):
        return self.lower.copy(), np.full(self.n, INF)

    def _points(self, xs):
        """The knot rows' points (nk, 3), then the segments' sample points: (ns, 3) one per
        row, or with the smooth minimum (ns·N_SAMPLES, 3), segment by segment."""
        feet = xs[:, FEET].reshape(-1, N_LEGS, 3)
        pk = feet[self.kk, self.ki]
        a, b = feet[self.sk, self.si], feet[self.sk + 1, self.si]
        if self.softmin:
            s = self.samples[None, :, None]
            ps = ((1.0 - s) * a[:, None] + s * b[:, None]).reshape(-1, 3)
        else:
            s = self.s[:, None]
            ps = (1.0 - s) * a + s * b
        return np.concatenate([pk, ps])

    def locate(self, row):
        if row < self.nk:
            return int(self.kk[row]), int(self.ki[row]), "m"
        return int(self.sk[row - self.nk]), int(self.si[row - self.nk]), "m"

    def _soft(self, x):
        """The smooth minimum of each segment's sample clearances x (ns, N) and the weights
        (ns, N) of the samples in it (its gradient in them)."""
        m = x.min(axis=1, keepdims=True)
        e = np.exp(-SWING_SOFTMIN_BETA * (x - m))
        total = e.sum(axis=1, keepdims=True)
        return m[:, 0] - np.log(total[:, 0]) / SWING_SOFTMIN_BETA, e / total

    def _clearances(self, xs):
        p = self._points(xs)
        h, g, hess = self.terrain.evaluate(p[:, 0], p[:, 1])
        return p[:, 2] - h, g, hess

    def values(self, xs, us):
        x, _, _ = self._clearances(xs)
        if not self.softmin:
            return x
        return np.concatenate([x[:self.nk], self._soft(x[self.nk:].reshape(-1, N_SAMPLES))[0]])

    def jac_parts(self, xs, us):
        x, g, _ = self._clearances(xs)
        d = np.concatenate([-g, np.ones((len(x), 1))], axis=1)
        if not self.softmin:
            d = d[:, None, :]
            s = self.s[:, None, None]
            return {"knot": d[:self.nk], "seg0": (1.0 - s) * d[self.nk:], "seg1": s * d[self.nk:]}
        _, w = self._soft(x[self.nk:].reshape(-1, N_SAMPLES))
        ds = d[self.nk:].reshape(-1, N_SAMPLES, 3)
        s = self.samples[None, :, None]
        return {"knot": d[:self.nk, None, :], "seg0": ((w[..., None] * (1.0 - s)) * ds).sum(axis=1)[:, None, :],
                "seg1": ((w[..., None] * s) * ds).sum(axis=1)[:, None, :]}

    def _curvature(self, hess, lam):
        """λ times the samples' own curvature, −λ ∇²h (N, 2, 2), as ``SWING_HESSIAN`` asks."""
        h = -lam[:, None, None] * hess
        if SWING_HESSIAN == "convex":
            return convex_part(h)
        if SWING_HESSIAN == "none":
            return np.zeros_like(h)
        return h

    def hess_parts(self, xs, us, lam):
        x, g, hess = self._clearances(xs)
        nk = self.nk
        if not self.softmin:
            h = self._curvature(hess, lam)
            s = self.s[:, None, None]
            hs = h[nk:]
            return {"knot": h[:nk], "seg00": (1.0 - s) ** 2 * hs, "seg11": s * s * hs, "seg10": s * (1.0 - s) * hs}
        ls = lam[nk:]
        _, w = self._soft(x[nk:].reshape(-1, N_SAMPLES))
        ns = len(ls)
        hk = self._curvature(hess[:nk], lam[:nk])
        # the samples' curvature, each weighted by its share w_j of the row's gradient
        hj = self._curvature(hess[nk:], np.repeat(ls, N_SAMPLES)).reshape(ns, N_SAMPLES, 2, 2) * w[..., None, None]
        s = self.samples[None, :, None, None]
        H = np.zeros((ns, 6, 6))
        H[:, 0:2, 0:2] = ((1.0 - s) ** 2 * hj).sum(axis=1)
        H[:, 3:5, 3:5] = (s * s * hj).sum(axis=1)
        H[:, 3:5, 0:2] = (s * (1.0 - s) * hj).sum(axis=1)
        # the smooth minimum's own curvature: −β (Σ w_j g_j g_jᵀ − ḡ ḡᵀ) times λ, negative
        # semidefinite for λ > 0 (where "convex" leaves it out)
        d = np.concatenate([-g[nk:], np.ones((len(x) - nk, 1))], axis=1).reshape(ns, N_SAMPLES, 3)
        sv = self.samples[None, :, None]
        gj = np.concatenate([(1.0 - sv) * d, sv * d], axis=2)                      # (ns, N, 6)
        gm = (w[..., None] * gj).sum(axis=1)
        cov = np.einsum("nj,nja,njb->nab", w, gj, gj) - gm[:, :, None] * gm[:, None, :]
        f = -SWING_SOFTMIN_BETA * ls
        if SWING_HESSIAN != "exact":
            f = np.maximum(f, 0.0)
        H += f[:, None, None] * cov
        return {"knot": hk, "seg00": H[:, 0:3, 0:3], "seg11": H[:, 3:6, 3:6], "seg10": H[:, 3:6, 0:3]}


class TerrainFriction(Group):
    """For every leg i in contact during interval k, with ``n, t1, t2`` at its foot at knot k::

        0 ≤ f·n ≤ force limit,   ±f·t1 − μ f·n ≤ 0,   ±f·t2 − μ f·n ≤ 0
    """

    name = "terrain_friction"
    #: linear in the forces: scaled with them (``QuadrupedNLP.scaling``)
    force_rows = True
    _SIGNS = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])

    def __init__(self, lay: Layout, contact: np.ndarray, terrain: Terrain, mu: float, force_limit: float):
        super().__init__()
        self.terrain, self.mu, self.force_limit = terrain, float(mu), float(force_limit)
        k, i = np.nonzero(contact[:-1])
        self.k, self.i = k, i
        N = len(k)
        self.n = 5 * N
        # rows [f·n, f·t1 − μ f·n, −f·t1 − μ f·n, f·t2 − μ f·n, −f·t2 − μ f·n] = C [n, t1, t2] f
        self.C = self._SIGNS.copy()
        self.C[1:, 0] = -self.mu
        r = 5 * np.arange(N)
        fcol = lay.u(k, 3 * i)
        pcol = lay.x(k, FEET0) + 3 * i
        self.jac = {"f": Block(r, fcol, 5, 3), "xy": Block(r, pcol, 5, 2)}
        self.hess = {"f/xy": Block(fcol, pcol, 3, 2), "xy": Block(pcol, pcol, 2, 2, "lower")}

    def bounds(self):
        lo = np.tile([0.0, -INF, -INF, -INF, -INF], len(self.k))
        hi = np.tile([self.force_limit, 0.0, 0.0, 0.0, 0.0], len(self.k))
        return lo, hi

    def row_keys(self):
        return np.repeat(self.k, 5), (5 * self.i[:, None] + np.arange(5)).ravel()

    def locate(self, row):
        return int(self.k[row // 5]), int(self.i[row // 5]), "N"

    def _args(self, xs, us):
        p = xs[:, FEET].reshape(-1, N_LEGS, 3)[self.k, self.i]
        f = us.reshape(-1, N_LEGS, 3)[self.k, self.i]
        return p, f

    def values(self, xs, us):
        p, f = self._args(xs, us)
        if not len(p):
            return np.zeros(0)
        fr, _, _ = _at(self.terrain, xs, self.k, self.i, "frame")
        return np.einsum("rj,njc,nc->nr", self.C, fr, f).ravel()

    def jac_parts(self, xs, us):
        p, f = self._args(xs, us)
        fr, d, _ = _at(self.terrain, xs, self.k, self.i, "frame")
        return {"f": np.einsum("rj,njc->nrc", self.C, fr), "xy": np.einsum("rj,njca,nc->nra", self.C, d, f)}

    def hess_parts(self, xs, us, lam):
        p, f = self._args(xs, us)
        _, d, d2 = _at(self.terrain, xs, self.k, self.i, "frame")
        w = lam.reshape(-1, 5) @ self.C                                    # (N, 3): weights of n, t1, t2
        return {"f/xy": np.einsum("nj,njca->nca", w, d), "xy": np.einsum("nj,njcab,nc->nab", w, d2, f)}


def swing_surface(terrain: Terrain) -> Envelope:
    """The surface the swing rows keep the feet above: the solid terrain's envelope with its
    edges blended over ``SWING_EDGE_WIDTH`` (``terrain_terms.Envelope``, at or above the
    terrain everywhere, gaps left out: a swing passes over a gap's far floor)."""
    return Envelope(terrain, SWING_EDGE_WIDTH)


def terrain_groups(lay: Layout, contact: np.ndarray, model, terrain: Terrain) -> list[Group]:
    """The terrain rows of a problem, in the order they are appended (docs/problem.md)."""
    ev = Evaluated  # the swing rows' own cache: their points are theirs
    feet = FeetCache(terrain)  # one for the rows at the feet
    out = [TerrainContact(lay, contact, feet),
           StanceSlope(lay, contact, feet, model.max_stance_slope_deg)]
    if any(isinstance(f, Gap) for f in terrain.features):
        out.append(StanceGap(lay, contact, terrain))
    zones = edge_zones(terrain, model.max_stance_slope_deg, EDGE_MARGIN)
    if zones:
        out.append(StanceEdge(lay, contact, terrain, zones))
    out += [SwingClearance(lay, contact, ev(swing_surface(terrain)), model.swing_clearance, model.swing_height),
            TerrainFriction(lay, contact, feet, model.friction, model.force_limit)]
    return [g for g in out if g.n > 0]


def off_gaps(terrain: Terrain, xy: np.ndarray, margin: float) -> np.ndarray:
    """Points (N, 2) moved out of every gap (widened by ``margin``) to its nearer end
    along the gap's direction: footholds for a first guess."""
    xy = np.array(xy, float)
    for f in terrain.features:
        if not isinstance(f, Gap):
            continue
        u, v = f.local(xy[:, 0], xy[:, 1])
        inside = (u > -margin) & (u < f.length + margin) & (np.abs(v) < f.half_width + margin)
        to = np.where(u < 0.5 * f.length, -margin, f.length + margin)
        c, s = f._axes()
        du = np.where(inside, to - u, 0.0)
        xy[:, 0] += du * c
        xy[:, 1] += du * s
    return xy


def place_feet(terrain: Terrain, xs: np.ndarray, contact: np.ndarray, clearance: float,
               lift: np.ndarray | None = None) -> None:
    """In place on ``xs`` (K, 25): stance feet on the surface under them, swing feet
    ``clearance`` + ``SWING_KNOT_MARGIN`` (+ ``lift`` (K, 4) m, if given) above the swing
    rows' surface (``swing_surface``) under them; the first and last knot are left as they
    are (fixed by the bounds)."""
    K = len(xs)
    feet = xs[:, FEET].reshape(K, N_LEGS, 3)
    inner = slice(1, K - 1)
    f = feet[inner]
    on = contact[inner]
    h = terrain.height(f[..., 0], f[..., 1])
    hs = swing_surface(terrain).height(f[..., 0], f[..., 1])
    up = clearance + SWING_KNOT_MARGIN + (0.0 if lift is None else lift[inner])
    f[..., 2] = np.where(on, h, np.maximum(hs, h) + up)
    xs[inner, FEET] = f.reshape(-1, 3 * N_LEGS)


def terrain_guess(terrain: Terrain, xs: np.ndarray, contact: np.ndarray, model) -> None:
    """In place on the flat initial guess ``xs`` (K, 25) (feet z: 0 in stance, the swing
    lift in swing): the body at its nominal height above the solid ground under it (its
    height over the start's and the goal's ground interpolated), the footholds moved out of
    the gaps and off the edges too steep to stand on (``StanceEdge``'s strips) and put on the
    surface, the swing feet above the swing rows' surface (``place_feet``)."""
    K = len(xs)
    solid = solid_terrain(terrain)
    p = xs[:, 0:3]
    h = solid.height(p[:, 0], p[:, 1])
    s = np.linspace(0.0, 1.0, K)
    p[:, 2] += h - ((1.0 - s) * h[0] + s * h[-1])
    feet = xs[:, FEET].reshape(K, N_LEGS, 3)
    lift = np.where(contact, 0.0, feet[..., 2])
    margin = terrain.edge_smoothing + 0.03
    inner = feet[1:K - 1]
    on = contact[1:K - 1]
    moved = off_gaps(terrain, inner[on][:, :2], margin)
    moved = off_zones(edge_zones(terrain, model.max_stance_slope_deg, EDGE_MARGIN), moved, 0.01)
    inner[on, :2] = moved
    xs[1:K - 1, FEET] = inner.reshape(-1, 3 * N_LEGS)
    place_feet(terrain, xs, contact, model.swing_clearance, lift)
