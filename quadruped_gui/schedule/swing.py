"""Swing phases: where the swing-height bound applies, and smooth foot arcs for replay.

A *swing* of leg i is a maximal run of knots with the foot in the air.  The foot is on
the ground at the knots just before and after it (and the start and goal feet are fixed
on the ground, so knots 0 and K−1 never count as free).  With ``Model.swing_height``
h > 0, the NLP bounds the foot's height below at the middle free knot of every swing
(``swing_mid_knots``): a simple variable bound, so IPOPT keeps its interior-point
steps and needs no complementarity.  ``swing_arc`` gives the feet between knots along a
shape-preserving cubic (monotone per coordinate between knots, so never below the
ground and without overshoot), for the replay.  numpy only.
"""

from __future__ import annotations

import numpy as np

from ..srbd import FEET, N_LEGS
from .contacts import swing_spans


def swing_runs(contact: np.ndarray) -> list[tuple[int, int, int]]:
    """Swings as (leg, first free knot, last free knot), contact (K, 4) bool; only runs
    with at least one free knot (not the fixed start or goal knot)."""
    K = np.asarray(contact).shape[0]
    runs = ((i, max(k, 1), min(e, K - 2)) for i, k, e in swing_spans(contact))
    return [(i, a, b) for i, a, b in runs if a <= b]


def swing_mid_knots(contact: np.ndarray) -> list[tuple[int, int]]:
    """(knot, leg) of the middle free knot of every swing, where the foot must be at
    least ``swing_height`` above the ground."""
    return [((a + b) // 2, i) for i, a, b in swing_runs(contact)]


def _pchip_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch–Carlson slopes (K, n) of samples y (K, n) at increasing times t (K,)."""
    h = np.diff(t)[:, None]
    d = np.diff(y, axis=0) / h
    m = np.zeros_like(y)
    if len(t) > 2:
        w1 = 2.0 * h[1:] + h[:-1]
        w2 = h[1:] + 2.0 * h[:-1]
        same = d[:-1] * d[1:] > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            hm = (w1 + w2) / (w1 / d[:-1] + w2 / d[1:])
        m[1:-1] = np.where(same, hm, 0.0)
    return m


def _fields(result):
    if isinstance(result, dict):
        arrays = result.get("arrays", result)
        return np.asarray(arrays["t"], float), np.asarray(arrays["x"], float)
    return np.asarray(result.t, float), np.asarray(result.x, float)


def swing_arc(result, t) -> np.ndarray:
    """World foot positions (4, 3) m at time ``t`` (s) — or (N, 4, 3) for N times — on
    smooth arcs through the plan's knots.  ``result``: a ``SolveResult``, a result file
    dict (``results.validate_result`` or the plain JSON: keys t, x).  Feet planted stay
    exactly still; between knots each coordinate is a monotone cubic, so a foot lifts
    off and lands with zero speed and never dips below the ground.  Times outside the
    plan are clamped to its ends."""
    times, x = _fields(result)
    feet = x[:, FEET]  # (K, 12)
    slopes = _pchip_slopes(times, feet)
    tq = np.clip(np.atleast_1d(np.asarray(t, float)), times[0], times[-1])
    k = np.clip(np.searchsorted(times, tq, side="right") - 1, 0, len(times) - 2)
    h = (times[k + 1] - times[k])[:, None]
    s = (tq - times[k])[:, None] / h
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    out = h00 * feet[k] + h10 * h * slopes[k] + h01 * feet[k + 1] + h11 * h * slopes[k + 1]
    out = out.reshape(-1, N_LEGS, 3)
    return out[0] if np.ndim(t) == 0 else out
