"""The terrain's features: ``Box``, ``Stairs``, ``Ramp``, ``Gap`` (numpy only).

Each feature is a frozen description in its own frame: ``u`` along its direction, ``v``
across (m), from its ``origin`` turned by ``angle_deg`` about z. Its height is separable,
``h = g(u) · w(v)``: a profile ``g`` along ``u`` (sums of blended steps and kinks, see
``height_map.step`` / ``ramp``) times the blended indicator ``w`` of ``|v| ≤ half_width``.
The rules, the edges and the bands are written out in docs/formats.md ("Terrain").

One table of fields per kind (``FIELDS``: file key, label, unit, rule, default) serves the
file reader (``format.terrain_from_dict``), and later the window's form; a feature checks
its fields when built and raises ``InputError`` naming the key (``size: …``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import InputError
from .height_map import ramp, step, step3, window, window3

REQUIRED = "required"
MAX_STEPS = 100


@dataclass(frozen=True)
class Field:
    """One key of a feature. ``rule``: ``xy`` (two numbers), ``size`` (two positive
    numbers), ``number``, ``positive`` (> 0) or ``count`` (a whole number 1 … MAX_STEPS);
    ``default`` is REQUIRED or the value a missing key takes."""

    key: str
    label: str
    unit: str
    rule: str
    default: object = REQUIRED

    def check(self, value):
        """The value normalised (floats, a tuple, an int count), else ``InputError`` naming
        the key."""
        if self.rule in ("xy", "size"):
            ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(map(_is_number, value))
            if ok and self.rule == "size":
                ok = all(v > 0 for v in value)
            if not ok:
                what = "two positive numbers" if self.rule == "size" else "two numbers"
                raise InputError(f"{self.key}: expected {what} [x, y] in {self.unit}, got {value!r}")
            return tuple(float(v) for v in value)
        if self.rule == "count":
            if not _is_number(value) or value != int(value) or not 1 <= value <= MAX_STEPS:
                raise InputError(f"{self.key}: expected a whole number from 1 to {MAX_STEPS}, got {value!r}")
            return int(value)
        if not _is_number(value) or (self.rule == "positive" and value <= 0):
            what = "a positive number" if self.rule == "positive" else "a number"
            raise InputError(f"{self.key}: expected {what} ({self.unit}), got {value!r}")
        return float(value)


def _is_number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


class Feature:
    """A raised or lowered patch of ground (subclasses are frozen dataclasses).

    Subclasses give ``kind``, ``FIELDS``, the frame (``origin``, ``angle_deg``), the
    extent along ``u`` (``u_extent``), the positions of the edges across (``u_edges``),
    ``half_width`` and the profile ``profile(u, e) -> (g, g', g'')``.
    """

    kind: ClassVar[str]
    FIELDS: ClassVar[tuple]

    def __post_init__(self):
        for f in self.FIELDS:
            object.__setattr__(self, f.key, f.check(getattr(self, f.key)))

    # ---- geometry (``Box`` overrides these)

    @property
    def origin(self) -> tuple[float, float]:
        return self.start

    @property
    def angle_deg(self) -> float:
        return self.direction_deg

    @property
    def half_width(self) -> float:
        return 0.5 * self.width

    @property
    def u_extent(self) -> tuple[float, float]:
        return 0.0, self.length

    @property
    def u_edges(self) -> tuple[float, ...]:
        return self.u_extent

    def profile(self, u: np.ndarray, e: float):
        raise NotImplementedError

    def profile3(self, u: np.ndarray, e: float) -> np.ndarray:
        """g‴(u), the third derivative of ``profile``."""
        raise NotImplementedError

    # ---- derived

    def _axes(self) -> tuple[float, float]:
        a = math.radians(self.angle_deg)
        return math.cos(a), math.sin(a)

    def local(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """The points' (u, v) in the feature frame, m."""
        c, s = self._axes()
        dx = np.asarray(x, dtype=float) - self.origin[0]
        dy = np.asarray(y, dtype=float) - self.origin[1]
        return c * dx + s * dy, -s * dx + c * dy

    def evaluate(self, x, y, e: float, order: int = 2):
        """This feature's share of the height (S), its gradient (S + (2,)) and Hessian
        (S + (2, 2)) at world points, for edge smoothing ``e`` (m); None beyond ``order``."""
        u, v = self.local(x, y)
        g, g1, g2 = self.profile(u, e)
        w, w1, w2 = window(v, -self.half_width, self.half_width, e)
        h = g * w
        if order < 1:
            return h, None, None
        c, s = self._axes()
        jac = np.array([[c, s], [-s, c]])                        # ∂(u, v)/∂(x, y)
        grad_local = np.stack([g1 * w, g * w1], axis=-1)
        grad = grad_local @ jac
        if order < 2:
            return h, grad, None
        hess_local = np.stack([np.stack([g2 * w, g1 * w1], -1), np.stack([g1 * w1, g * w2], -1)], -2)
        return h, grad, jac.T @ hess_local @ jac

    def third(self, x, y, e: float) -> np.ndarray:
        """This feature's share of the third derivatives of the height, S + (2, 2, 2)."""
        u, v = self.local(x, y)
        g = (*self.profile(u, e), self.profile3(u, e))
        w = (*window(v, -self.half_width, self.half_width, e), window3(v, -self.half_width, self.half_width, e))
        local = np.empty(np.shape(u) + (2, 2, 2))
        for a in range(2):
            for b in range(2):
                for c in range(2):
                    nv = a + b + c  # how many of the three derivatives are across (v)
                    local[..., a, b, c] = g[3 - nv] * w[nv]
        cs, sn = self._axes()
        jac = np.array([[cs, sn], [-sn, cs]])
        # Σ_abc local_abc J_ai J_bj J_ck, one index at a time (a four-operand einsum is slow)
        t = np.tensordot(local, jac, axes=([-1], [0]))          # … a b k
        t = np.tensordot(t, jac, axes=([-2], [0]))              # … a k j
        t = np.tensordot(t, jac, axes=([-3], [0]))              # … k j i
        return np.swapaxes(t, -1, -3)

    def contains(self, x, y) -> np.ndarray:
        """S booleans: the point lies on the feature's sharp footprint (edges included)."""
        u, v = self.local(x, y)
        lo, hi = self.u_extent
        return (u >= lo) & (u <= hi) & (np.abs(v) <= self.half_width)

    def edges(self) -> np.ndarray:
        """(M, 2, 2): the edges as world segments [[x0, y0], [x1, y1]], m: the edges across
        at each of ``u_edges``, then the two sides ``v = ±half_width``."""
        lo, hi = self.u_extent
        hw = self.half_width
        local = [((u, -hw), (u, hw)) for u in self.u_edges] + [((lo, -hw), (hi, -hw)), ((lo, hw), (hi, hw))]
        c, s = self._axes()
        rot = np.array([[c, -s], [s, c]])
        return np.array(local) @ rot.T + np.asarray(self.origin)

    def edge_distance(self, x, y) -> np.ndarray:
        """S: the distance (m) from the point to the nearest of this feature's edges,
        measured in the feature frame as the larger of the distance across the edge and
        the distance beyond its ends (the bands of docs/formats.md are ``< e/2``)."""
        u, v = self.local(x, y)
        lo, hi = self.u_extent
        hw = self.half_width
        beyond_sides = np.maximum(np.abs(v) - hw, 0.0)
        across = np.min([np.maximum(np.abs(u - ue), beyond_sides) for ue in self.u_edges], axis=0)
        beyond_ends = np.maximum(np.maximum(lo - u, u - hi), 0.0)
        return np.minimum(across, np.maximum(np.abs(np.abs(v) - hw), beyond_ends))

    def to_dict(self) -> dict:
        """The file object (every key, defaults included)."""
        out = {"kind": self.kind}
        for f in self.FIELDS:
            value = getattr(self, f.key)
            out[f.key] = list(value) if isinstance(value, tuple) else value
        return out


_START = Field("start", "start", "m", "xy")
_DIRECTION = Field("direction_deg", "direction", "°", "number", 0.0)
_WIDTH = Field("width", "width", "m", "positive")


@dataclass(frozen=True)
class Box(Feature):
    """A block of ``height`` (m; negative: a pit) over the rectangle ``size`` (x, y extents
    before the turn, m) centred at ``center``, turned by ``yaw_deg`` about z.
    ``g(u) = height · w(u; −size_x/2, size_x/2)``, across ``|v| ≤ size_y/2``."""

    center: tuple
    size: tuple
    height: float
    yaw_deg: float = 0.0

    kind: ClassVar[str] = "box"
    FIELDS: ClassVar[tuple] = (Field("center", "centre", "m", "xy"), Field("size", "size", "m", "size"),
                               Field("height", "height", "m", "number"),
                               Field("yaw_deg", "yaw", "°", "number", 0.0))

    @property
    def origin(self):
        return self.center

    @property
    def angle_deg(self):
        return self.yaw_deg

    @property
    def half_width(self):
        return 0.5 * self.size[1]

    @property
    def u_extent(self):
        return -0.5 * self.size[0], 0.5 * self.size[0]

    def profile(self, u, e):
        lo, hi = self.u_extent
        return tuple(self.height * p for p in window(u, lo, hi, e))

    def profile3(self, u, e):
        lo, hi = self.u_extent
        return self.height * window3(u, lo, hi, e)


@dataclass(frozen=True)
class Stairs(Feature):
    """``count`` steps up along ``direction_deg`` from ``start`` (the middle of the first
    riser), ``width`` across: ``(i+1)·rise`` over ``[i·run, (i+1)·run)``, zero beyond
    ``count·run``. ``g(u) = rise · (Σᵢ step(u − i·run) − count · step(u − count·run))``."""

    start: tuple
    width: float
    run: float
    rise: float
    count: int
    direction_deg: float = 0.0

    kind: ClassVar[str] = "stairs"
    FIELDS: ClassVar[tuple] = (_START, _DIRECTION, _WIDTH, Field("run", "run", "m", "positive"),
                               Field("rise", "rise", "m", "number"), Field("count", "steps", "", "count"))

    @property
    def u_extent(self):
        return 0.0, self.count * self.run

    @property
    def u_edges(self):
        return tuple(i * self.run for i in range(self.count + 1))

    def profile(self, u, e):
        risers = [step(u - i * self.run, e) for i in range(self.count)]
        top = step(u - self.count * self.run, e)
        return tuple(self.rise * (sum(r[k] for r in risers) - self.count * top[k]) for k in range(3))

    def profile3(self, u, e):
        return self.rise * (sum(step3(u - i * self.run, e) for i in range(self.count))
                            - self.count * step3(u - self.count * self.run, e))


@dataclass(frozen=True)
class Ramp(Feature):
    """A plane rising from 0 at ``start`` to ``rise`` at ``length`` along ``direction_deg``,
    ``width`` across, zero beyond. ``g(u) = rise/length · (ramp(u) − ramp(u − length))
    − rise · step(u − length)``."""

    start: tuple
    width: float
    length: float
    rise: float
    direction_deg: float = 0.0

    kind: ClassVar[str] = "ramp"
    FIELDS: ClassVar[tuple] = (_START, _DIRECTION, _WIDTH, Field("length", "length", "m", "positive"),
                               Field("rise", "rise", "m", "number"))

    def profile(self, u, e):
        slope = self.rise / self.length
        a, b, drop = ramp(u, e), ramp(u - self.length, e), step(u - self.length, e)
        return tuple(slope * (a[k] - b[k]) - self.rise * drop[k] for k in range(3))

    def profile3(self, u, e):
        slope = self.rise / self.length  # the kink's third derivative is the step's second
        return slope * (step(u, e)[2] - step(u - self.length, e)[2]) - self.rise * step3(u - self.length, e)


@dataclass(frozen=True)
class Gap(Feature):
    """A strip ``length`` long along ``direction_deg`` from ``start``, ``width`` across,
    where the ground drops by ``depth`` (default 1 m, deeper than any leg reaches).
    ``g(u) = −depth · w(u; 0, length)``."""

    start: tuple
    width: float
    length: float
    depth: float = 1.0
    direction_deg: float = 0.0

    kind: ClassVar[str] = "gap"
    FIELDS: ClassVar[tuple] = (_START, _DIRECTION, _WIDTH, Field("length", "length", "m", "positive"),
                               Field("depth", "depth", "m", "positive", 1.0))

    def profile(self, u, e):
        return tuple(-self.depth * p for p in window(u, 0.0, self.length, e))

    def profile3(self, u, e):
        return -self.depth * window3(u, 0.0, self.length, e)


KINDS = {cls.kind: cls for cls in (Box, Stairs, Ramp, Gap)}
