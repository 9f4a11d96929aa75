"""The Terrain tab's logic, display-free: a feature's field typed as text and checked by
the file's own reader (so a refused value reads as it would in a file,
``terrain.features[1].size: …``), the list edits (add, duplicate, delete, reorder,
move, resize) as new ``Terrain`` values, the presets sized to the robot, and the height
a pose stands at over the terrain.

Every function returns a new ``Terrain`` (the document keeps the old one for undo).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..schedule.reach import stance_on
from ..srbd import Model
from ..terrain import KINDS, Box, Gap, Ramp, Stairs, Terrain
from ..terrain.format import feature_from_dict

PATH = "terrain"
TOWR_LEG_HEIGHT = 0.5  # m: about how high TOWR's quadrupeds stand (ANYmal 0.46, HyQ 0.58)
PRESETS = ("kerb", "stairs", "ramp with plateau", "gap", "TOWR block", "TOWR stairs", "TOWR gap", "TOWR slope")


def feature_path(i: int) -> str:
    return f"{PATH}.features[{i}]"


def field_parts(kind: str) -> list[tuple[str, int | None, str, str]]:
    """The entries of a kind's form: (file key, index into an [x, y] pair or None, label,
    unit), in the order of the kind's ``FIELDS``."""
    out = []
    for f in KINDS[kind].FIELDS:
        if f.rule in ("xy", "size"):
            out += [(f.key, 0, f"{f.label} x", f.unit), (f.key, 1, f"{f.label} y", f.unit)]
        else:
            out.append((f.key, None, f.label, f.unit))
    return out


def part_text(feature, key: str, index: int | None) -> str:
    """What the entry of one part shows (``%g`` of the full value)."""
    v = getattr(feature, key)
    v = v[index] if index is not None else v
    return f"{v:g}"


def _parse(path: str, text: str):
    s = str(text).strip().replace(",", ".")
    if not s:
        raise InputError(f"{path}: enter a number")
    try:
        v = float(s)
    except ValueError:
        raise InputError(f"{path}: {text!r} is not a number") from None
    return int(v) if v.is_integer() and "." not in s and "e" not in s.lower() else v


def with_part(terrain: Terrain, i: int, key: str, index: int | None, text: str) -> Terrain:
    """``terrain`` with one part of feature ``i`` set from ``text``; ``InputError`` with the
    file reader's message (``terrain.features[i].key: …``)."""
    f = terrain.features[i]
    d = f.to_dict()
    value = _parse(f"{feature_path(i)}.{key}", text)
    if index is not None:
        pair = list(d[key])
        pair[index] = value
        value = pair
    d[key] = value
    return replace_feature(terrain, i, feature_from_dict(d, feature_path(i)))


def replace_feature(terrain: Terrain, i: int, feature) -> Terrain:
    feats = list(terrain.features)
    feats[i] = feature
    return Terrain(terrain.edge_smoothing, tuple(feats))


def with_smoothing(terrain: Terrain, text: str) -> Terrain:
    """``terrain`` with the edge smoothing typed; the file's message when refused."""
    value = _parse(f"{PATH}.edge_smoothing", text)
    try:
        return Terrain(value, terrain.features)
    except InputError as e:
        raise InputError(f"{PATH}.{e}") from None


def added(terrain: Terrain, feature) -> Terrain:
    return Terrain(terrain.edge_smoothing, terrain.features + (feature,))


def duplicated(terrain: Terrain, i: int, offset: float = 0.0) -> Terrain:
    """A copy of feature ``i`` just after it (moved by ``offset`` m along x and y)."""
    f = terrain.features[i]
    copy = moved(f, offset, offset) if offset else f
    feats = list(terrain.features)
    feats.insert(i + 1, copy)
    return Terrain(terrain.edge_smoothing, tuple(feats))


def deleted(terrain: Terrain, i: int) -> Terrain:
    feats = list(terrain.features)
    del feats[i]
    return Terrain(terrain.edge_smoothing, tuple(feats))


def reordered(terrain: Terrain, i: int, j: int) -> Terrain:
    """Feature ``i`` moved to place ``j`` in the list."""
    feats = list(terrain.features)
    feats.insert(j, feats.pop(i))
    return Terrain(terrain.edge_smoothing, tuple(feats))


def _round(v: float) -> float:
    return round(float(v), 4)


def moved(feature, dx: float, dy: float):
    """The feature translated by (dx, dy) m (its centre or start)."""
    key = "center" if isinstance(feature, Box) else "start"
    x, y = getattr(feature, key)
    d = feature.to_dict()
    d[key] = [_round(x + dx), _round(y + dy)]
    return feature_from_dict(d, "feature")


def resized(feature, length: float | None = None, width: float | None = None):
    """The feature with a new extent along its direction (``length``: a box's size x, a
    ramp's or gap's length, the run of each of a stair's steps times their count) and/or
    across (``width``, a box's size y), each kept at least 1 cm; the edge at the start (a
    box: the one opposite the handle) stays where it is."""
    d = feature.to_dict()
    c, s = math.cos(math.radians(feature.angle_deg)), math.sin(math.radians(feature.angle_deg))
    if isinstance(feature, Box):
        sx, sy = feature.size
        nx = max(0.01, length) if length is not None else sx
        ny = max(0.01, width) if width is not None else sy
        cx, cy = feature.center  # the corner at (−sx/2, −sy/2) in the box's frame stays
        du, dv = (nx - sx) / 2.0, (ny - sy) / 2.0
        d["size"] = [_round(nx), _round(ny)]
        d["center"] = [_round(cx + c * du - s * dv), _round(cy + s * du + c * dv)]
    else:
        if length is not None:
            if isinstance(feature, Stairs):
                d["run"] = _round(max(0.01, length / feature.count))
            else:
                d["length"] = _round(max(0.01, length))
        if width is not None:
            d["width"] = _round(max(0.01, width))
    return feature_from_dict(d, "feature")


def length_of(feature) -> float:
    lo, hi = feature.u_extent
    return hi - lo


def width_of(feature) -> float:
    return 2.0 * feature.half_width


def handles(feature) -> dict[str, tuple[float, float]]:
    """Where a feature is grabbed in the top view (world x, y, m): ``move`` its middle,
    ``length`` the middle of its far edge along its direction, ``width`` the middle of
    its side at +v."""
    lo, hi = feature.u_extent
    hw = feature.half_width
    c, s = math.cos(math.radians(feature.angle_deg)), math.sin(math.radians(feature.angle_deg))
    ox, oy = feature.origin

    def world(u, v):
        return ox + c * u - s * v, oy + s * u + c * v

    mid = 0.5 * (lo + hi)
    return {"move": world(mid, 0.0), "length": world(hi, 0.0), "width": world(mid, hw)}


HANDLE_INSET = 1e-3  # m: a handle's height is taken this far inside the feature, past the blend


def handle_points(terrain: Terrain, i: int) -> dict[str, tuple[float, float, float]]:
    """``handles`` of feature ``i`` with the height the view draws the ground at there
    (world x, y, z, m): ``Terrain.ground_height`` just inside the feature (off its blended
    edge), so a raised feature's dots sit on its top (a box's height, the top step of
    stairs at their far edge) and a gap's on its rim."""
    f = terrain.features[i]
    lo, hi = f.u_extent
    hw = f.half_width
    m = 0.5 * terrain.edge_smoothing + HANDLE_INSET
    c, s = math.cos(math.radians(f.angle_deg)), math.sin(math.radians(f.angle_deg))
    ox, oy = f.origin
    mid = 0.5 * (lo + hi)
    out = {}
    for name, (u, v) in (("move", (mid, 0.0)), ("length", (hi, 0.0)), ("width", (mid, hw))):
        ui, vi = min(max(u, lo + m), hi - m), min(max(v, -hw + m), hw - m)  # inside
        z = float(terrain.ground_height(ox + c * ui - s * vi, oy + s * ui + c * vi))
        out[name] = (ox + c * u - s * v, oy + s * u + c * v, z)
    return out


def surface_point(terrain: Terrain, ray_point, iterations: int = 6):
    """The point where a line of sight meets the ground the view draws (``ground_height``):
    ``ray_point(z)`` gives the line's (x, y, z) at height z (or None); from z = 0, z is
    taken again at the height under the point found (a fixed point: the line is steep in
    the top camera). Returns (3,) world m or None."""
    p = ray_point(0.0)
    for _ in range(iterations):
        if p is None:
            return None
        z = float(terrain.ground_height(p[0], p[1]))
        if abs(z - p[2]) < 1e-6:
            break
        p = ray_point(z)
    return p


def dragged(feature, handle: str, start_xy, now_xy, original=None):
    """``original`` (the feature when the drag began; default ``feature``) after dragging
    ``handle`` from ``start_xy`` to ``now_xy`` (world m)."""
    f = original if original is not None else feature
    dx, dy = now_xy[0] - start_xy[0], now_xy[1] - start_xy[1]
    if handle == "move":
        return moved(f, dx, dy)
    c, s = math.cos(math.radians(f.angle_deg)), math.sin(math.radians(f.angle_deg))
    du, dv = c * dx + s * dy, -s * dx + c * dy
    if handle == "length":
        return resized(f, length=length_of(f) + du)
    if handle == "width":
        return resized(f, width=width_of(f) + (dv if isinstance(f, Box) else 2.0 * dv))
    raise ValueError(handle)


def describe(i: int, feature) -> str:
    """One line of the feature list: ``1 stairs 3 × 0.35 m, rise 0.05 m at (2, 1)``."""
    f = feature
    if isinstance(f, Box):
        what = f"{f.size[0]:g} × {f.size[1]:g} m, {'pit' if f.height < 0 else 'height'} {abs(f.height):g} m"
    elif isinstance(f, Stairs):
        what = f"{f.count} × {f.run:g} m, rise {f.rise:g} m"
    elif isinstance(f, Ramp):
        what = f"{f.length:g} m, rise {f.rise:g} m"
    else:
        what = f"{f.length:g} m long"
    x, y = f.origin
    return f"{i + 1}  {f.kind} {what} at ({x:g}, {y:g})"


# Presets ---------------------------------------------------------------------------------

def _heading(initial_xy, final_xy) -> float:
    dx, dy = final_xy[0] - initial_xy[0], final_xy[1] - initial_xy[1]
    if math.hypot(dx, dy) < 1e-6:
        return 0.0
    return round(math.degrees(math.atan2(dy, dx)), 2)


def preset(name: str, model: Model, initial_xy=(1.0, 1.0), final_xy=None) -> tuple:
    """The features of a preset (``PRESETS``), sized to the robot (leg height L, body
    length B) and laid ahead of the start ``initial_xy`` toward the goal ``final_xy``
    (+x when it is the same point or None), across a width of 3 B (lengths of the robot-sized ones to the centimetre):

    * ``kerb``: a box 0.24 L high (8 cm for the default robot), 2 B long, from B ahead;
    * ``stairs``: 3 steps of 0.15 L rise and B/3 run from B ahead, then a landing box
      2 B long at their top height;
    * ``ramp with plateau``: a ramp B long rising 0.45 L from B ahead, then a plateau
      box 1.5 B long at its height;
    * ``gap``: a gap 0.6 L long, 1.3 B ahead;
    * ``TOWR block`` / ``stairs`` / ``gap`` / ``slope``: TOWR's examples
      (``height_map_examples.cc``) with every length scaled by ``L / TOWR_LEG_HEIGHT``
      and x measured from the start: a block 0.5 high and 3.5 long from 1.0; two steps
      of 0.2 (0.4 run) then a 1.0 top at 0.4 from 1.0 (which ends in a drop); a gap 0.5
      long from 1.0, 1.5 deep; a slope up 0.7 over 1.0 from 1.0 and down over the next
      1.0.
    """
    if name not in PRESETS:
        raise InputError(f"terrain preset: unknown {name!r} ({', '.join(PRESETS)})")
    final_xy = initial_xy if final_xy is None else final_xy
    heading = _heading(initial_xy, final_xy)
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    L, B = model.leg_height, model.body_size[0]
    k = L / TOWR_LEG_HEIGHT
    width = round(3.0 * B, 1)

    def at(u):  # the point u ahead of the start, rounded to the millimetre
        return (round(initial_xy[0] + c * u, 3), round(initial_xy[1] + s * u, 3))

    def r(v, digits=3):
        return round(float(v), digits)

    def box(u0, length, height):  # a box from u0 ahead, ``length`` long
        return Box(at(u0 + length / 2.0), (r(length), width), r(height), heading)

    a = r(B, 2)
    if name == "kerb":
        return (box(a, r(2 * B, 2), r(0.24 * L, 2)),)
    if name == "stairs":
        rise, run = r(0.15 * L, 2), r(B / 3.0, 2)
        return (Stairs(at(a), width, run, rise, 3, heading), box(r(a + 3 * run), r(2 * B, 2), r(3 * rise)))
    if name == "ramp with plateau":
        rise = r(0.45 * L, 2)
        return (Ramp(at(a), width, a, rise, heading), box(2 * a, r(1.5 * B, 2), rise))
    if name == "gap":
        return (Gap(at(r(1.3 * B, 2)), width, r(0.6 * L, 2), 1.0, heading),)
    if name == "TOWR block":
        return (box(1.0 * k, 3.5 * k, 0.5 * k),)
    if name == "TOWR stairs":
        run, rise = r(0.4 * k), r(0.2 * k)
        return (Stairs(at(r(1.0 * k)), width, run, rise, 1, heading),
                box(r(1.0 * k) + run, 1.0 * k, 2 * rise))
    if name == "TOWR gap":
        return (Gap(at(r(1.0 * k)), width, r(0.5 * k), r(1.5 * k), heading),)
    # TOWR slope: up, then down (a ramp turned about, rising toward the top)
    up, top = r(1.0 * k), r(0.7 * k)
    far = at(r(1.0 * k) + 2 * up)
    return (Ramp(at(r(1.0 * k)), width, up, top, heading),
            Ramp(far, width, up, top, r((heading + 180.0 + 180.0) % 360.0 - 180.0)))


def new_feature(kind: str, model: Model, initial_xy=(1.0, 1.0), final_xy=None):
    """A feature of ``kind`` as "add" makes it: the preset of that kind's first feature
    (the kerb's box, the stairs, the ramp, the gap)."""
    name = {"box": "kerb", "stairs": "stairs", "ramp": "ramp with plateau", "gap": "gap"}[kind]
    return preset(name, model, initial_xy, final_xy)[0]


# Standing on it --------------------------------------------------------------------------

def stand_height(model: Model, terrain: Terrain, position, quat) -> float:
    """The CoM z (m) at which the pose stands at the model's nominal height
    (``stand_height``) over the terrain under its nominal feet (their mean height, the
    feet over a gap left out; the ground under the CoM when every foot is)."""
    feet = stance_on(model, terrain, position, quat)
    ok = ~np.asarray(terrain.in_gap(feet[:, 0], feet[:, 1]), bool)
    if ok.any():
        ground = float(np.mean(feet[ok, 2]))
    else:
        ground = float(terrain.height(position[0], position[1]))
    return round(ground + model.stand_height, 4)
