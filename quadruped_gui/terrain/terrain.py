"""The terrain: flat ground at z = 0 plus the sum of its features (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .features import Feature, Gap
from .height_map import HeightMap

DEFAULT_EDGE_SMOOTHING = 0.02


@dataclass(frozen=True)
class Terrain(HeightMap):
    """``h(x, y) = Σ_features g_f(u_f) · w_f(v_f)`` (m): the heights of overlapping features
    add, and with no features the ground is flat at z = 0. ``edge_smoothing`` (m, ≥ 0) is the
    total width over which every edge is blended (docs/formats.md, "Terrain")."""

    edge_smoothing: float = DEFAULT_EDGE_SMOOTHING
    features: tuple = ()

    def __post_init__(self):
        e = self.edge_smoothing
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not np.isfinite(e) or e < 0:
            raise InputError(f"edge_smoothing: expected a number ≥ 0 (m), got {e!r}")
        object.__setattr__(self, "edge_smoothing", float(e))
        object.__setattr__(self, "features", tuple(self.features))
        for i, f in enumerate(self.features):
            if not isinstance(f, Feature):
                raise InputError(f"features[{i}]: expected a feature, got {type(f).__name__}")

    @property
    def is_flat(self) -> bool:
        return not self.features

    def evaluate(self, x, y, order: int = 2):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        h = np.zeros(x.shape)
        grad = np.zeros(x.shape + (2,)) if order >= 1 else None
        hess = np.zeros(x.shape + (2, 2)) if order >= 2 else None
        for f in self.features:
            fh, fg, fH = f.evaluate(x, y, self.edge_smoothing, order)
            h += fh
            if order >= 1:
                grad += fg
            if order >= 2:
                hess += fH
        return h, grad, hess

    def third(self, x, y) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.zeros(x.shape + (2, 2, 2))
        for f in self.features:
            out += f.third(x, y, self.edge_smoothing)
        return out

    def gaps_at(self, x, y) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.full(x.shape, -1)
        for i in reversed(range(len(self.features))):
            f = self.features[i]
            if isinstance(f, Gap):
                out[f.contains(x, y)] = i
        return out

    def feature_at(self, x, y) -> np.ndarray:
        """S ints: for each point the index of the feature whose sharp footprint holds it,
        the last in the list (the topmost) where several do; −1 for none."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.full(x.shape, -1)
        for i, f in enumerate(self.features):
            out[f.contains(x, y)] = i
        return out

    def ground_height(self, x, y) -> np.ndarray:
        """S: the height without the gaps' drops (the level of a gap's rim, where the 3D
        view draws it as a hole), m; ``height`` wherever no gap reaches."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        h = np.zeros(x.shape)
        for f in self.features:
            if not isinstance(f, Gap):
                h += f.evaluate(x, y, self.edge_smoothing, order=0)[0]
        return h

    def edges(self) -> np.ndarray:
        """(M, 2, 2): every feature's edges as world segments, m."""
        parts = [f.edges() for f in self.features]
        return np.concatenate(parts) if parts else np.zeros((0, 2, 2))

    def edge_distance(self, x, y) -> np.ndarray:
        """S: the distance (m) to the nearest edge of any feature (``Feature.edge_distance``);
        infinite on flat ground."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.full(x.shape, np.inf)
        for f in self.features:
            out = np.minimum(out, f.edge_distance(x, y))
        return out


FLAT = Terrain()
