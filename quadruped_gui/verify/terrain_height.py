"""The checker's own reading of the terrain format (docs/formats.md, "Terrain"): numpy only
and nothing else of ours, so that ``check`` does not trust the optimiser's surface.

It works on the scenario's ``terrain`` object as read from a result file (a dict, or
None for flat ground), with the format's defaults for missing keys; the file was
validated when it was solved. Each feature becomes its list of blended terms along its
direction, ``g(u) = Σ c · B(u − a)`` with ``B`` the smoothstep ``S`` or its integral ``K``,
times the blended band across it, ``S(v + b) − S(v − b)``.
"""

from __future__ import annotations

import math

import numpy as np

EDGE_SMOOTHING = 0.02
GAP_DEPTH = 1.0


def _smoothstep(d, e):
    """S(d) and S'(d) (docs/formats.md)."""
    if e == 0:
        return np.where(d >= 0, 1.0, 0.0), np.zeros_like(d)
    t = np.minimum(np.maximum(d / e + 0.5, 0.0), 1.0)
    return 10 * t**3 - 15 * t**4 + 6 * t**5, (30 * t**2 - 60 * t**3 + 30 * t**4) / e


def _kink(d, e):
    """K(d) = ∫ S and K'(d) = S(d)."""
    s, _ = _smoothstep(d, e)
    if e == 0:
        return np.maximum(d, 0.0), s
    t = np.minimum(np.maximum(d / e + 0.5, 0.0), 1.0)
    k = np.where(d >= e / 2, d, e * (t**6 - 3 * t**5 + 2.5 * t**4))
    return k, s


def _frame(f: dict):
    """(origin, angle θ in rad, half width b, [u₀, u₁], the u of the edges across) of a feature."""
    kind = f["kind"]
    if kind == "box":
        sx, sy = f["size"]
        return f["center"], math.radians(f.get("yaw_deg", 0)), sy / 2, (-sx / 2, sx / 2), (-sx / 2, sx / 2)
    th = math.radians(f.get("direction_deg", 0))
    if kind == "stairs":
        n, run = int(f["count"]), f["run"]
        return f["start"], th, f["width"] / 2, (0.0, n * run), tuple(i * run for i in range(n + 1))
    return f["start"], th, f["width"] / 2, (0.0, f["length"]), (0.0, f["length"])


def _terms(f: dict) -> list[tuple[str, float, float]]:
    """g(u) as (S or K, where, coefficient) terms."""
    kind = f["kind"]
    if kind == "box":
        half = f["size"][0] / 2
        return [("S", -half, f["height"]), ("S", half, -f["height"])]
    if kind == "stairs":
        n = int(f["count"])
        return [("S", i * f["run"], f["rise"]) for i in range(n)] + [("S", n * f["run"], -n * f["rise"])]
    if kind == "ramp":
        slope = f["rise"] / f["length"]
        return [("K", 0.0, slope), ("K", f["length"], -slope), ("S", f["length"], -f["rise"])]
    if kind == "gap":
        depth = f.get("depth", GAP_DEPTH)
        return [("S", 0.0, -depth), ("S", f["length"], depth)]
    raise ValueError(f"unknown terrain feature kind {kind!r}")


def _features(terrain):
    if not terrain:
        return EDGE_SMOOTHING, []
    return float(terrain.get("edge_smoothing", EDGE_SMOOTHING)), list(terrain.get("features", []))


def _uv(f, x, y):
    (ox, oy), th, *_ = _frame(f)
    c, s = math.cos(th), math.sin(th)
    return c * (x - ox) + s * (y - oy), -s * (x - ox) + c * (y - oy), c, s


def height_and_gradient(terrain, x, y) -> tuple[np.ndarray, np.ndarray]:
    """The height h (shape of x, m) and its gradient [h_x, h_y] (shape + (2,)) at world points."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    e, features = _features(terrain)
    h = np.zeros(x.shape)
    hx = np.zeros(x.shape)
    hy = np.zeros(x.shape)
    for f in features:
        u, v, c, s = _uv(f, x, y)
        b = _frame(f)[2]
        g = np.zeros(x.shape)
        dg = np.zeros(x.shape)
        for which, a, coef in _terms(f):
            val, der = (_smoothstep if which == "S" else _kink)(u - a, e)
            g += coef * val
            dg += coef * der
        lo, dlo = _smoothstep(v + b, e)
        hi, dhi = _smoothstep(v - b, e)
        w, dw = lo - hi, dlo - dhi
        du, dv = dg * w, g * dw                                 # ∂h/∂u, ∂h/∂v
        h += g * w
        hx += c * du - s * dv
        hy += s * du + c * dv
    return h, np.stack([hx, hy], axis=-1)


def height(terrain, x, y) -> np.ndarray:
    return height_and_gradient(terrain, x, y)[0]


def normal(terrain, x, y) -> np.ndarray:
    """The unit upward normal (−h_x, −h_y, 1)/|·|, shape of x + (3,)."""
    _, grad = height_and_gradient(terrain, x, y)
    n = np.concatenate([-grad, np.ones(grad.shape[:-1] + (1,))], axis=-1)
    return n / np.sqrt((n * n).sum(axis=-1, keepdims=True))


def slope_deg(terrain, x, y) -> np.ndarray:
    _, grad = height_and_gradient(terrain, x, y)
    return np.degrees(np.arctan(np.hypot(grad[..., 0], grad[..., 1])))


def in_gap(terrain, x, y) -> np.ndarray:
    """Booleans: the point lies in a gap (0 ≤ u ≤ length, |v| ≤ width/2, rims included)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = np.zeros(x.shape, dtype=bool)
    for f in _features(terrain)[1]:
        if f["kind"] == "gap":
            u, v, _, _ = _uv(f, x, y)
            out |= (u >= 0) & (u <= f["length"]) & (np.abs(v) <= f["width"] / 2)
    return out


def edge_distance(terrain, x, y) -> np.ndarray:
    """The distance (m) to the nearest feature edge, measured as in docs/formats.md ("Edges
    and bands"); infinite on flat ground."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = np.full(x.shape, np.inf)
    for f in _features(terrain)[1]:
        u, v, _, _ = _uv(f, x, y)
        _, _, b, (u0, u1), across = _frame(f)
        for cu in across:
            out = np.minimum(out, np.maximum(np.abs(u - cu), np.maximum(np.abs(v) - b, 0)))
        out = np.minimum(out, np.maximum(np.abs(np.abs(v) - b), np.maximum(np.maximum(u0 - u, u - u1), 0)))
    return out
