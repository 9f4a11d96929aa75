"""The 3D wireframe scene, display-free: view matrices, primitives, paint order.

Pipeline (4×4 homogeneous matrices, column vectors, world points ``(x, y, z, 1)``)::

    clip = T_screen(cx + pan_x, cy + pan_y) · S(s, −s, 1) · P(D)
           · R_x(elevation) · BASE · R_z(azimuth) · T(−target) · p_world
    u = clip_x / clip_w,  v = clip_y / clip_w   (pixels, v downwards)
    depth = clip_w                               (distance from the eye along the view axis, m)

``BASE`` maps world axes to the camera (screen right = world y, screen up = world z,
toward the viewer = world x), so with azimuth = elevation = 0 the view is the report's
"z up, y right, x toward the viewer". ``R_z(azimuth)`` turns the world about its z
axis (left/right drags), ``R_x(elevation)`` tilts it about the screen's horizontal axis,
which is the world y axis of the start view (up/down drags). ``P(D)`` is a perspective
with the eye at distance ``D`` from the target; ``s = zoom · D`` so that ``zoom`` is in
pixels per metre at the target's depth. Pan is a translation of the projected image,
which in homogeneous coordinates is the plain 4×4 translation applied before the
divide. Items are painted far-to-near (painter's algorithm) with the ground layer
(terrain, grid, x/y axes, contact marks) first when the eye is above the ground.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..model import kinematics
from ..srbd import LEGS, Model, foot_slice, quat_to_rot
from ..schedule.contacts import swing_spans

log = logging.getLogger(__name__)

# --------------------------------------------------------------------------------------
# 4×4 homogeneous matrices (display-free).

BASE = np.array([[0.0, 1.0, 0.0, 0.0],    # camera X (right)  = world y
                 [0.0, 0.0, 1.0, 0.0],    # camera Y (up)     = world z
                 [1.0, 0.0, 0.0, 0.0],    # camera Z (toward) = world x
                 [0.0, 0.0, 0.0, 1.0]])


def translation(tx: float, ty: float, tz: float) -> np.ndarray:
    """4×4 translation by ``(tx, ty, tz)``."""
    m = np.eye(4)
    m[:3, 3] = (tx, ty, tz)
    return m


def scaling(sx: float, sy: float, sz: float) -> np.ndarray:
    """4×4 scaling."""
    return np.diag([float(sx), float(sy), float(sz), 1.0])


def rotation_x(angle: float) -> np.ndarray:
    """4×4 rotation about the x axis by ``angle`` rad (right-handed)."""
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[1, 1], m[1, 2], m[2, 1], m[2, 2] = c, -s, s, c
    return m


def rotation_y(angle: float) -> np.ndarray:
    """4×4 rotation about the y axis by ``angle`` rad (right-handed)."""
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = c, s, -s, c
    return m


def rotation_z(angle: float) -> np.ndarray:
    """4×4 rotation about the z axis by ``angle`` rad (right-handed)."""
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[0, 0], m[0, 1], m[1, 0], m[1, 1] = c, -s, s, c
    return m


def perspective(distance: float) -> np.ndarray:
    """4×4 perspective with the eye on the camera Z axis at ``distance`` (m).

    Camera point ``(X, Y, Z, 1)`` ↦ ``(X, Y, Z, D − Z)``: after the divide, a point at
    the target's depth (Z = 0) keeps its size divided by D; nearer points grow.
    """
    m = np.eye(4)
    m[3, 2] = -1.0
    m[3, 3] = float(distance)
    return m


def to_homogeneous(points: np.ndarray) -> np.ndarray:
    """(N, 3) → (N, 4) with w = 1."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.hstack([points, np.ones((points.shape[0], 1))])


def apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Homogeneous image (N, 4) of world points (N, 3) under a 4×4 matrix."""
    return to_homogeneous(points) @ np.asarray(matrix, dtype=float).T


def project(matrix: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Screen positions (N, 2) px and depths (N,) m of world points (N, 3).

    A point at or behind the eye (depth ≤ 0) gets NaN screen coordinates.
    """
    h = apply(matrix, points)
    w = h[:, 3]
    ok = w > 1e-9
    uv = np.full((h.shape[0], 2), np.nan)
    uv[ok] = h[ok, :2] / w[ok, None]
    return uv, w


SENSITIVITY = {"low": 0.5, "normal": 1.0, "high": 2.0}
DEG_PER_PX = 0.4  # rotation per pixel of drag at normal sensitivity
ZOOM_STEP = 1.12  # zoom factor per wheel notch at normal sensitivity
DEFAULT_AZIMUTH = -35.0  # deg
DEFAULT_ELEVATION = 22.0  # deg


@dataclass(frozen=True)
class View:
    """Camera parameters; ``matrix()`` composes them into the 4×4 world→screen matrix.

    ``azimuth``/``elevation`` deg, ``zoom`` px per m at the target, ``pan`` px,
    ``target`` (3,) world m, ``distance`` eye–target m.
    """

    azimuth: float = DEFAULT_AZIMUTH
    elevation: float = DEFAULT_ELEVATION
    zoom: float = 100.0
    pan: tuple = (0.0, 0.0)
    target: tuple = (2.5, 2.5, 0.0)
    distance: float = 25.0

    def camera_matrix(self) -> np.ndarray:
        """World → camera (before the perspective), 4×4."""
        return (rotation_x(math.radians(self.elevation)) @ BASE
                @ rotation_z(math.radians(self.azimuth)) @ translation(*(-np.asarray(self.target))))

    def matrix(self, width: float, height: float) -> np.ndarray:
        """World → homogeneous screen (pixels after the divide), 4×4."""
        s = self.zoom * self.distance
        return (translation(width / 2.0 + self.pan[0], height / 2.0 + self.pan[1], 0.0)
                @ scaling(s, -s, 1.0) @ perspective(self.distance) @ self.camera_matrix())

    def eye(self) -> np.ndarray:
        """Eye position (3,) in world coordinates, m."""
        return (np.linalg.inv(self.camera_matrix()) @ np.array([0.0, 0.0, self.distance, 1.0]))[:3]

    # Interaction ---------------------------------------------------------------------
    def rotated(self, dx_px: float, dy_px: float, sensitivity: str = "normal") -> "View":
        """Left-drag by (dx, dy) px: about world z (dx) and the screen horizontal (dy)."""
        k = DEG_PER_PX * SENSITIVITY[sensitivity]
        az = (self.azimuth + k * dx_px + 180.0) % 360.0 - 180.0
        el = min(90.0, max(-90.0, self.elevation + k * dy_px))
        return replace(self, azimuth=az, elevation=el)

    def panned(self, dx_px: float, dy_px: float, sensitivity: str = "normal") -> "View":
        """Right-drag by (dx, dy) px: the image follows the pointer (× sensitivity)."""
        k = SENSITIVITY[sensitivity]
        return replace(self, pan=(self.pan[0] + k * dx_px, self.pan[1] + k * dy_px))

    def zoomed(self, notches: float, at: tuple | None = None, size: tuple | None = None,
               sensitivity: str = "normal") -> "View":
        """Wheel: ``notches`` > 0 zooms in; the screen point ``at`` (px) stays put."""
        f = ZOOM_STEP ** (notches * SENSITIVITY[sensitivity])
        zoom = min(1e5, max(1e-2, self.zoom * f))
        f = zoom / self.zoom
        pan = self.pan
        if at is not None and size is not None:
            cx, cy = size[0] / 2.0, size[1] / 2.0
            pan = (at[0] - cx - f * (at[0] - cx - pan[0]), at[1] - cy - f * (at[1] - cy - pan[1]))
        return replace(self, zoom=zoom, pan=pan)


def world_box(ranges: Sequence[float]) -> np.ndarray:
    """(8, 3) corners of the first-octant box ``[0, X] × [0, Y] × [0, Z]``."""
    x, y, z = ranges
    return np.array([[i * x, j * y, k * z] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)


def fitted_view(ranges: Sequence[float], width: float, height: float,
                azimuth: float = DEFAULT_AZIMUTH, elevation: float = DEFAULT_ELEVATION,
                margin: float = 0.88, focus: np.ndarray | None = None) -> View:
    """The reset view: the world box (or ``focus`` points (N, 3)) fills the canvas.

    The target is the centre of the terrain (z = 0) or of ``focus``.
    """
    ranges = np.asarray(ranges, dtype=float)
    pts = world_box(ranges) if focus is None else np.asarray(focus, float).reshape(-1, 3)
    if focus is None:
        target = (ranges[0] / 2.0, ranges[1] / 2.0, 0.0)
    else:
        target = tuple((pts.min(axis=0) + pts.max(axis=0)) / 2.0)
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) or 1.0
    view = View(azimuth=azimuth, elevation=elevation, zoom=1.0, pan=(0.0, 0.0),
                target=target, distance=2.5 * diag)
    # With no pan and a zero-size viewport, screen positions scale linearly with zoom.
    uv, _ = project(view.matrix(0.0, 0.0), pts)
    span = np.maximum(np.nanmax(uv, axis=0) - np.nanmin(uv, axis=0), 1e-9)
    zoom = margin * min(width / span[0], height / span[1])
    view = replace(view, zoom=float(zoom))
    uv, _ = project(view.matrix(0.0, 0.0), pts)
    mid = (np.nanmin(uv, axis=0) + np.nanmax(uv, axis=0)) / 2.0
    return replace(view, pan=(-float(mid[0]), -float(mid[1])))


# --------------------------------------------------------------------------------------
# The scene (display-free): points and primitives.

LEG_COLOURS = {"LF": "#e00000", "LH": "#d4a800", "RF": "#8b4513", "RH": "#a020f0"}
AXIS_COLOURS = ("#c62828", "#2e7d32", "#1565c0")
TERRAIN_FILL = "#e4ecdc"
TERRAIN_GRID = "#c3cfb9"
BODY_COLOUR = "#263238"
GHOST_COLOUR = "#9aa5ad"
PATH_COLOUR = "#ff8f00"
BACKGROUND = "#fafafa"

GROUND, SPACE = 0, 1  # layers

# Edges of a box whose corners are ordered (±x, ±y, ±z) as in ``box_corners``.
BOX_EDGES = ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7),
             (0, 4), (1, 5), (2, 6), (3, 7))


def box_corners(size: Sequence[float]) -> np.ndarray:
    """(8, 3) corners of a box of ``size`` (lx, ly, lz) centred at the origin, body frame."""
    lx, ly, lz = (s / 2.0 for s in size)
    return np.array([[i * lx, j * ly, k * lz] for i in (1, -1) for j in (1, -1) for k in (1, -1)])


def nice_step(extent: float, max_ticks: int = 10) -> float:
    """A 1-2-5 step that puts at most ``max_ticks`` ticks on ``[0, extent]``."""
    raw = extent / max_ticks
    mag = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * mag >= raw - 1e-12:
            return m * mag
    return 10.0 * mag


@dataclass
class Primitive:
    """One canvas item: ``kind`` line/point/text/polygon/mark over point indices ``idx``.

    ``style`` holds Tk options (fill, width, dash, …); ``radius`` px for points and
    marks; ``layer`` GROUND or SPACE; ``label`` names a hoverable point.
    """

    key: tuple
    kind: str
    idx: tuple
    layer: int = SPACE
    style: dict = field(default_factory=dict)
    radius: float = 0.0
    text: str = ""
    label: str = ""


@dataclass(frozen=True)
class RobotPose:
    """A robot to draw: CoM ``position`` (3,) world m, ``quat`` (4,) body→world, scalar
    first, ``feet`` (4, 3) world m, ``contact`` (4,) bool or None, ``ghost`` style."""

    position: tuple
    quat: tuple
    feet: tuple
    contact: tuple | None = None
    ghost: bool = False

    @classmethod
    def standing(cls, model: Model, position, quat, ghost: bool = False) -> "RobotPose":
        """The nominal stance of a pose (feet on the ground)."""
        feet = model.stance(position, quat)
        return cls(tuple(map(float, position)), tuple(map(float, quat)),
                   tuple(map(tuple, feet)), None, ghost)


class SceneBuilder:
    """Collects world points and primitives; ``add_point`` returns the point index."""

    def __init__(self):
        self.points: list = []
        self.prims: list[Primitive] = []

    def add_point(self, p) -> int:
        self.points.append(p)
        return len(self.points) - 1

    def add_points(self, pts: np.ndarray) -> list[int]:
        start = len(self.points)
        self.points.extend(np.asarray(pts, float))
        return list(range(start, start + len(pts)))

    def array(self) -> np.ndarray:
        return np.array(self.points, dtype=float).reshape(-1, 3)


def static_scene(ranges: Sequence[float], show_axes: bool) -> tuple[np.ndarray, list[Primitive]]:
    """World axes (first octant, ticks and labels) and the terrain ``[0, X] × [0, Y]``."""
    sb = SceneBuilder()
    if not show_axes:
        return sb.array(), sb.prims
    x, y, z = (float(r) for r in ranges)
    c = sb.add_points([[0, 0, 0], [x, 0, 0], [x, y, 0], [0, y, 0]])
    sb.prims.append(Primitive(("terrain",), "polygon", tuple(c), GROUND,
                              {"fill": TERRAIN_FILL, "outline": TERRAIN_GRID}))
    step = nice_step(max(x, y))
    for i, v in enumerate(np.arange(step, x - 1e-9, step)):
        a, b = sb.add_point([v, 0, 0]), sb.add_point([v, y, 0])
        sb.prims.append(Primitive(("grid", "x", i), "line", (a, b), GROUND, {"fill": TERRAIN_GRID}))
    for i, v in enumerate(np.arange(step, y - 1e-9, step)):
        a, b = sb.add_point([0, v, 0]), sb.add_point([x, v, 0])
        sb.prims.append(Primitive(("grid", "y", i), "line", (a, b), GROUND, {"fill": TERRAIN_GRID}))
    o = sb.add_point([0, 0, 0])
    for axis, (extent, name) in enumerate(zip((x, y, z), "xyz")):
        end = np.zeros(3)
        end[axis] = extent
        e = sb.add_point(end)
        layer = GROUND if axis < 2 else SPACE
        sb.prims.append(Primitive(("axis", name), "line", (o, e), layer,
                                  {"fill": AXIS_COLOURS[axis], "width": 2, "arrow": "last"}))
        lbl = end.copy()
        lbl[axis] += 0.04 * max(x, y, z)
        sb.prims.append(Primitive(("axis-label", name), "text", (sb.add_point(lbl),), layer,
                                  {"fill": AXIS_COLOURS[axis], "font": ("TkDefaultFont", 11, "bold")},
                                  text=name))
        ax_step = nice_step(extent, 5)
        for i, v in enumerate(np.arange(ax_step, extent - 1e-9, ax_step)):
            p = np.zeros(3)
            p[axis] = v
            q = p.copy()
            q[1 if axis == 0 else 0] = -0.012 * max(x, y, z)
            sb.prims.append(Primitive(("tick", name, i), "text", (sb.add_point(q),), layer,
                                      {"fill": "#607080", "font": ("TkDefaultFont", 8)},
                                      text=f"{v:g}"))
    return sb.array(), sb.prims


STALE_PATH_COLOUR = "#b0bec5"
FRONT_LENGTH = 0.18  # m, the front marker's length beyond the body's front face


def robot_scene(model: Model, robots: Sequence[RobotPose], show_robot: bool, show_points: bool,
                path: np.ndarray | None = None, start: int = 0,
                path_current: bool = True) -> tuple[np.ndarray, list[Primitive]]:
    """Body boxes, legs (the seed's hip → foot; a robot's with legs hip → knee → foot,
    ``leg_chains``), the CoM point, a front marker (a line from the
    front face's centre along the body x axis), vertex and foot points, contact marks
    and the CoM path (grey when ``path_current`` is False: a plan of earlier edits);
    point indices start at ``start``."""
    sb = SceneBuilder()
    corners_b = box_corners(model.body_size)
    hips_b = model.hips
    for r, robot in enumerate(robots):
        if not show_robot:
            break
        rot = quat_to_rot(np.asarray(robot.quat, float))
        p = np.asarray(robot.position, float)
        corners = p + corners_b @ rot.T
        hips = p + hips_b @ rot.T
        feet = np.asarray(robot.feet, float).reshape(4, 3)
        ci = [start + i for i in sb.add_points(corners)]
        hi = [start + i for i in sb.add_points(hips)]
        fi = [start + i for i in sb.add_points(feet)]
        body = GHOST_COLOUR if robot.ghost else BODY_COLOUR
        width = 1 if robot.ghost else 2
        dash = (4, 3) if robot.ghost else ()
        for e, (a, b) in enumerate(BOX_EDGES):
            sb.prims.append(Primitive(("robot", r, "edge", e), "line", (ci[a], ci[b]), SPACE,
                                      {"fill": body, "width": width, "dash": dash}))
        chains = leg_chains(model, p, rot, feet) if model.robot is not None else None
        for i, leg in enumerate(LEGS):
            colour = GHOST_COLOUR if robot.ghost else LEG_COLOURS[leg]
            if chains is None:
                sb.prims.append(Primitive(("robot", r, "leg", i), "line", (hi[i], fi[i]), SPACE,
                                          {"fill": colour, "width": width + 1, "dash": dash}))
            else:
                _leg_prims(sb, chains, r, i, hi[i], fi[i], start, colour, width, dash,
                           "goal" if robot.ghost else "robot", show_points)
            if robot.contact is not None and robot.contact[i]:
                g = feet[i].copy()  # on the ground under the foot (a step's tread on terrain)
                sb.prims.append(Primitive(("robot", r, "contact", i), "mark", (start + sb.add_point(g),),
                                          GROUND, {"outline": LEG_COLOURS[leg], "width": 2, "fill": ""},
                                          radius=7.0))
        front_b = np.array([[model.body_size[0] / 2.0, 0.0, 0.0],
                            [model.body_size[0] / 2.0 + FRONT_LENGTH, 0.0, 0.0]])
        fr = [start + i for i in sb.add_points(p + front_b @ rot.T)]
        sb.prims.append(Primitive(("robot", r, "front"), "line", (fr[0], fr[1]), SPACE,
                                  {"fill": body, "width": width + 1, "dash": dash, "arrow": "last"}))
        who = "goal" if robot.ghost else "robot"
        com = start + sb.add_point(p)
        sb.prims.append(Primitive(("robot", r, "com"), "point", (com,), SPACE,
                                  {"fill": "#ffffff", "outline": body, "width": 2}, radius=4.5,
                                  label=f"{who} CoM"))
        if show_points:
            for v in range(8):
                sb.prims.append(Primitive(("robot", r, "vertex", v), "point", (ci[v],), SPACE,
                                          {"fill": body, "outline": body}, radius=2.5,
                                          label=f"{who} body vertex {v + 1}"))
            for i, leg in enumerate(LEGS):
                colour = GHOST_COLOUR if robot.ghost else LEG_COLOURS[leg]
                sb.prims.append(Primitive(("robot", r, "foot", i), "point", (fi[i],), SPACE,
                                          {"fill": colour, "outline": "#000000"}, radius=4.0,
                                          label=f"{who} {leg} foot"))
    if path is not None and len(path) >= 2:
        pi = [start + i for i in sb.add_points(np.asarray(path, float).reshape(-1, 3))]
        colour = PATH_COLOUR if path_current else STALE_PATH_COLOUR
        sb.prims.append(Primitive(("path",), "polyline", tuple(pi), SPACE,
                                  {"fill": colour, "width": 1, "dash": (2, 2)}))
    return sb.array(), sb.prims


STATIC_KEYS = ("terrain", "grid", "axis", "axis-label", "tick")  # key heads of ``static_scene``

UNREACHABLE_COLOUR = "#000000"  # apart from every leg's colour
UNREACHABLE_SIZE = 0.03  # m, half the cross on a foot out of reach


@dataclass(frozen=True)
class LegChains:
    """A robot's legs drawn at one pose, world m, (4, 3) each in the order LF LH RF RH:
    ``hfe`` the hip flexion joint (the hip abduction joint's offset), ``knee``, ``tip`` the
    foot's centre as the leg reaches it (the plan's foot raised by the foot radius, or, for
    a foot out of reach, the leg stretched towards it); ``q`` (4, 3) the joint angles (rad)
    and ``reachable`` (4,) bool."""

    hfe: np.ndarray
    knee: np.ndarray
    tip: np.ndarray
    q: np.ndarray
    reachable: np.ndarray


@dataclass(frozen=True)
class _Legs:
    """A robot's four legs as one leg of array parameters, (4,) each (``lower``/``upper``
    (4, 3)), in the order LF LH RF RH: ``model.kinematics``'s functions broadcast over them,
    so one call computes all four legs."""

    hip: np.ndarray
    foot_radius: np.ndarray
    thigh: np.ndarray
    shank: np.ndarray
    hfe_offset: tuple
    abduction_offset: np.ndarray
    side: np.ndarray
    knee_sign: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


_LEGS_CACHE: list = []  # (robot, _Legs), the latest few robots drawn


def _stacked_legs(robot) -> _Legs:
    for r, legs in _LEGS_CACHE:
        if r is robot:
            return legs
    gs = [robot.leg(name) for name in LEGS]

    def arr(attr):
        return np.array([getattr(g, attr) for g in gs], dtype=float)

    legs = _Legs(hip=arr("hip"), foot_radius=arr("foot_radius"), thigh=arr("thigh"), shank=arr("shank"),
                 hfe_offset=tuple(arr("hfe_offset").T), abduction_offset=arr("abduction_offset"),
                 side=arr("side"), knee_sign=arr("knee_sign"), lower=arr("lower"), upper=arr("upper"))
    _LEGS_CACHE.insert(0, (robot, legs))
    del _LEGS_CACHE[8:]
    return legs


def leg_chains(model: Model, position, rot, feet) -> LegChains:
    """Each leg of ``model.robot`` with its foot (contact point) at ``feet`` (4, 3) world m,
    the body at ``position`` (3,) with rotation ``rot`` (3, 3) body→world: the joint angles
    by ``model.kinematics.inverse_kinematics`` (each leg's knee direction), the knee by
    ``kinematics.knee_position`` and the stretched foot by ``kinematics.foot_position``
    (the four legs in one call of each)."""
    legs = _stacked_legs(model.robot)
    p = np.asarray(position, float)
    rot = np.asarray(rot, float)
    centre = np.asarray(feet, float).reshape(4, 3).copy()
    centre[:, 2] += legs.foot_radius
    ik = kinematics.inverse_kinematics(legs, (centre - p) @ rot - legs.hip)
    q = ik.q
    c, s = np.cos(q[:, 0]), np.sin(q[:, 0])
    ox, oz = legs.hfe_offset
    vy = legs.side * legs.abduction_offset
    hfe_b = np.stack([ox, c * vy - s * oz, s * vy + c * oz], axis=-1)
    joints_b = np.concatenate([hfe_b, kinematics.knee_position(legs, q), kinematics.foot_position(legs, q)])
    joints_b += np.tile(legs.hip, (3, 1))
    w = p + joints_b @ rot.T
    return LegChains(w[:4], w[4:8], w[8:], q, np.asarray(ik.reachable, bool))


def _leg_prims(sb: SceneBuilder, chains: LegChains, r: int, i: int, hip: int, foot: int, start: int,
               colour: str, width: int, dash, who: str, show_points: bool) -> None:
    """One leg of a robot with legs: hip → hip flexion joint (thin), thigh, shank to the
    foot; a foot out of reach: the shank ends where the stretched leg does, a dashed line
    goes on to the foot and a black cross marks it (``UNREACHABLE_COLOUR``)."""
    leg = LEGS[i]
    a, k = (start + j for j in sb.add_points([chains.hfe[i], chains.knee[i]]))
    style = {"fill": colour, "width": width + 1, "dash": dash}
    sb.prims.append(Primitive(("robot", r, "hip", i), "line", (hip, a), SPACE,
                              {"fill": colour, "width": width, "dash": dash}))
    sb.prims.append(Primitive(("robot", r, "thigh", i), "line", (a, k), SPACE, style))
    if chains.reachable[i]:
        sb.prims.append(Primitive(("robot", r, "shank", i), "line", (k, foot), SPACE, style))
    else:
        t = start + sb.add_point(chains.tip[i])
        sb.prims.append(Primitive(("robot", r, "shank", i), "line", (k, t), SPACE, style))
        sb.prims.append(Primitive(("robot", r, "reach", i), "line", (t, foot), SPACE,
                                  {"fill": UNREACHABLE_COLOUR, "width": 1, "dash": (2, 2)}))
        # A cross on the foot, UNREACHABLE_SIZE m each way, over the leg colours' rings.
        f = sb.points[foot - start]
        d = UNREACHABLE_SIZE
        x = [start + j for j in sb.add_points(f + np.array([[d, d, 0], [-d, -d, 0], [d, -d, 0], [-d, d, 0]]))]
        for n, (a, b) in enumerate(((x[0], x[1]), (x[2], x[3]))):
            sb.prims.append(Primitive(("robot", r, "unreachable", i, n), "line", (a, b), SPACE,
                                      {"fill": UNREACHABLE_COLOUR, "width": width + 1}))
        sb.prims.append(Primitive(("robot", r, "unreachable", i), "point", (foot,), SPACE,
                                  {"fill": UNREACHABLE_COLOUR, "outline": UNREACHABLE_COLOUR}, radius=2.0,
                                  label=f"{who} {leg} foot out of the leg's reach"))
    if show_points:
        sb.prims.append(Primitive(("robot", r, "knee", i), "point", (k,), SPACE,
                                  {"fill": colour, "outline": "#000000"}, radius=3.0, label=f"{who} {leg} knee"))


def paint_order(prims: Sequence[Primitive], depth: np.ndarray, eye_above_ground: bool) -> list[int]:
    """Indices of ``prims`` in drawing order: ground layer first when the eye is above the
    ground (else last; in it the ground plane, its grid, the terrain's features far to
    near, then the marks on them), and inside the 3D layer far-to-near by the mean depth of each
    primitive's points (points a hair nearer than the lines that end on them)."""
    ground = [n for n, pr in enumerate(prims) if pr.layer == GROUND]
    space = [n for n, pr in enumerate(prims) if pr.layer != GROUND]
    if space:  # the mean depths of all primitives at once
        lengths = np.array([len(prims[n].idx) for n in space])
        flat = np.fromiter((i for n in space for i in prims[n].idx), dtype=np.intp, count=int(lengths.sum()))
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        d = np.add.reduceat(np.asarray(depth, float)[flat], starts) / lengths
        d -= 1e-6 * np.array([prims[n].kind in ("point", "text") for n in space])
        far_to_near = [space[j] for j in np.argsort(-d, kind="stable").tolist()]
    else:
        far_to_near = []
    # The ground plane under its grid and axes; over them the terrain's features, far to
    # near (a step's riser hides the tread behind it); over those the marks on the ground
    # (contact marks, the support polygon), polygons first.
    groups: list[list[int]] = [[], [], [], []]
    for n in ground:
        head, kind = prims[n].key[0], prims[n].kind
        if head == "feature":
            groups[2].append(n)
        elif head in STATIC_KEYS:
            groups[0 if kind == "polygon" else 1].append(n)
        else:
            groups[3].append(n)
    if groups[2]:
        d = np.array([np.mean(np.asarray(depth, float)[list(prims[n].idx)]) for n in groups[2]])
        groups[2] = [groups[2][j] for j in np.argsort(-d, kind="stable").tolist()]
    groups[3].sort(key=lambda n: 0 if prims[n].kind == "polygon" else 1)
    ground = groups[0] + groups[1] + groups[2] + groups[3]
    return ground + far_to_near if eye_above_ground else far_to_near + ground


# --------------------------------------------------------------------------------------
# Overlays (display-free): forces, friction pyramids, support polygon, CoM projection,
# swing-foot paths, the plan's footholds and a ghost of another plan. Each function returns (points (N, 3),
# primitives) with point indices starting at ``start``, as ``robot_scene`` does.

OVERLAYS = ("forces", "pyramids", "support", "com", "swing", "footholds", "ghost")
DEFAULT_FORCE_SCALE_BW = 0.5  # arrow length (m) of a force equal to the body weight
PYRAMID_HEIGHT = 0.15  # m
SUPPORT_FILL = "#cfe0f3"
SUPPORT_OUTLINE = "#1565c0"
COM_COLOUR = "#0d47a1"
FORCE_COLOUR = "#009e73"  # apart from the leg colours, so an arrow along a leg shows
_TINY_FORCE = 1e-6  # N


def _moved(p: Primitive, key=None, idx=None, style=None) -> Primitive:
    """``p`` with a new key, indices or style (``dataclasses.replace``, without its cost
    on the hundred primitives of every frame)."""
    return Primitive(p.key if key is None else key, p.kind, p.idx if idx is None else idx, p.layer,
                     p.style if style is None else style, p.radius, p.text, p.label)


def _offset(prims: list[Primitive], start: int) -> list[Primitive]:
    return [_moved(p, idx=tuple([start + i for i in p.idx])) for p in prims]


def force_arrows(feet, forces, scale: float, start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """Ground-reaction force arrows from each foot, ``feet`` (4, 3) world m, ``forces``
    (4, 3) world N, length ``scale`` m per N (e.g. ``DEFAULT_FORCE_SCALE_BW / (m g)``);
    no arrow for a zero force."""
    feet = np.asarray(feet, float).reshape(4, 3)
    forces = np.asarray(forces, float).reshape(4, 3)
    sb = SceneBuilder()  # one colour for all arrows: the foot they start at names the leg
    for i in range(4):
        if np.linalg.norm(forces[i]) <= _TINY_FORCE:
            continue
        a, b = sb.add_point(feet[i]), sb.add_point(feet[i] + scale * forces[i])
        sb.prims.append(Primitive(("overlay", "force", i), "line", (a, b), SPACE,
                                  {"fill": FORCE_COLOUR, "width": 3, "arrow": "last"}))
    return sb.array(), _offset(sb.prims, start)


ARROW_BW_PX = 70.0  # on screen: a force of the body weight, at the view's zoom
PYRAMID_PX = 30.0  # on screen: a friction pyramid's height
LINE_WIDTH_PX_PER_M = 200.0  # the zoom (px per m) at which overlay lines have their nominal width


@dataclass(frozen=True)
class OverlaySizes:
    """Overlay sizes for a view: ``force_scale`` m per N, ``pyramid_height`` m and
    ``width_scale`` (a factor on the overlays' line widths)."""

    force_scale: float
    pyramid_height: float
    width_scale: float


def overlay_sizes(px_per_m: float, weight: float) -> OverlaySizes:
    """Sizes that read at a zoom of ``px_per_m`` (``View.zoom``): a body-weight arrow
    about ``ARROW_BW_PX`` long and pyramids about ``PYRAMID_PX`` tall on screen (within
    bounds in metres, so that extreme zooms stay sensible), lines wider when zoomed in."""
    m_per_px = 1.0 / max(float(px_per_m), 1e-9)
    arrow_bw = min(max(ARROW_BW_PX * m_per_px, 0.05), 2.0)
    pyramid = min(max(PYRAMID_PX * m_per_px, 0.03), 0.6)
    width = min(max(float(px_per_m) / LINE_WIDTH_PX_PER_M, 0.75), 2.0)
    return OverlaySizes(arrow_bw / float(weight), pyramid, width)


def force_scale_text(scale: float, weight: float) -> str:
    """The legend of ``force_arrows``: how long an arrow of the body weight is."""
    return f"force arrows: {scale * weight:.2f} m = body weight ({weight:.0f} N)"


def friction_pyramids(feet, contact, mu: float, height: float = PYRAMID_HEIGHT,
                      start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """The linearised friction pyramid ``|f_x|, |f_y| ≤ μ f_z`` of each foot in contact:
    apex at the foot, ``height`` m tall, edges along ``(±μ, ±μ, 1)``."""
    feet = np.asarray(feet, float).reshape(4, 3)
    sb = SceneBuilder()
    corners = np.array([[mu, mu, 1.0], [-mu, mu, 1.0], [-mu, -mu, 1.0], [mu, -mu, 1.0]]) * height
    for i, leg in enumerate(LEGS):
        if not contact[i]:
            continue
        apex = sb.add_point(feet[i])
        ring = sb.add_points(feet[i] + corners)
        style = {"fill": LEG_COLOURS[leg], "width": 1, "dash": (3, 2)}
        for e, c in enumerate(ring):
            sb.prims.append(Primitive(("overlay", "pyramid", i, e), "line", (apex, c), SPACE, dict(style)))
            sb.prims.append(Primitive(("overlay", "pyramid", i, 4 + e), "line", (c, ring[(e + 1) % 4]), SPACE,
                                      dict(style)))
    return sb.array(), _offset(sb.prims, start)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Indices of the convex hull of (N, 2) points, counter-clockwise (monotone chain)."""
    pts = np.asarray(points, float)
    order = sorted(range(len(pts)), key=lambda i: (pts[i, 0], pts[i, 1]))

    def cross(o, a, b):
        return (pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1]) - (pts[a, 1] - pts[o, 1]) * (pts[b, 0] - pts[o, 0])

    def chain(seq):
        out = []
        for i in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], i) <= 1e-12:
                out.pop()
            out.append(i)
        return out

    if len(order) <= 2:
        return np.array(order, dtype=int)
    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=int)


def ground_under(terrain, xy) -> np.ndarray:
    """(N,) the height (m) the view draws the ground at under the points ``xy`` (N, 2):
    0 on flat ground (``terrain`` None or flat), else ``Terrain.ground_height`` (the
    terrain's height, a gap at its rim's level, where its hole is drawn)."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    if terrain is None or terrain.is_flat:
        return np.zeros(len(xy))
    return np.asarray(terrain.ground_height(xy[:, 0], xy[:, 1]), float).reshape(-1)


def support_polygon(feet, contact, start: int = 0, terrain=None) -> tuple[np.ndarray, list[Primitive]]:
    """The support polygon on the ground (on ``terrain``'s surface under each foot, when
    given): convex hull of the feet in contact (a line for two feet, a mark for one,
    nothing in flight); the key names the kind, so a canvas that keeps items by key never
    reshapes one kind into another."""
    feet = np.asarray(feet, float).reshape(4, 3)
    on = [i for i in range(4) if contact[i]]
    sb = SceneBuilder()
    if not on:
        return sb.array(), []
    g = feet[on].copy()
    g[:, 2] = ground_under(terrain, g[:, :2])
    hull = convex_hull_2d(g[:, :2]) if len(on) >= 3 else np.arange(len(on))
    idx = tuple(sb.add_points(g[hull]))
    if len(idx) >= 3:
        sb.prims.append(Primitive(("overlay", "support", "polygon"), "polygon", idx, GROUND,
                                  {"fill": SUPPORT_FILL, "outline": SUPPORT_OUTLINE, "width": 2}))
    elif len(idx) == 2:
        sb.prims.append(Primitive(("overlay", "support", "line"), "line", idx, GROUND,
                                  {"fill": SUPPORT_OUTLINE, "width": 3}))
    else:
        sb.prims.append(Primitive(("overlay", "support", "mark"), "mark", idx, GROUND,
                                  {"outline": SUPPORT_OUTLINE, "width": 3, "fill": ""}, radius=4.0))
    return sb.array(), _offset(sb.prims, start)


def com_projection(position, start: int = 0, terrain=None) -> tuple[np.ndarray, list[Primitive]]:
    """The CoM's ground projection: a filled mark on the ground under the CoM (at
    ``(x, y, 0)``, or on ``terrain``'s surface there: ``ground_under``) and a dashed drop
    line from the CoM, ``position`` (3,) world m."""
    p = np.asarray(position, float).reshape(3)
    g = p.copy()
    g[2] = ground_under(terrain, p[:2])[0]
    sb = SceneBuilder()
    a, b = sb.add_point(p), sb.add_point(g)
    sb.prims.append(Primitive(("overlay", "com", "drop"), "line", (a, b), SPACE,
                              {"fill": COM_COLOUR, "width": 1, "dash": (2, 3)}))
    sb.prims.append(Primitive(("overlay", "com", "mark"), "mark", (sb.add_point(g),), GROUND,
                              {"outline": "#ffffff", "width": 1, "fill": COM_COLOUR}, radius=5.0,
                              label="CoM ground projection"))
    return sb.array(), _offset(sb.prims, start)


def swing_phases(contact: np.ndarray) -> list[tuple[int, int, int]]:
    """(leg, first, last) knot ranges of each swing, ``contact`` (K, 4) bool: from the last
    contact knot before lift-off (or the first knot) to the touchdown knot (or the last)."""
    K = np.asarray(contact).shape[0]
    return [(i, max(k - 1, 0), min(e + 1, K - 1)) for i, k, e in swing_spans(contact)]


def swing_paths(x: np.ndarray, contact: np.ndarray, start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """Each swing foot's path through the knots, ``x`` (K, 25) states, ``contact`` (K, 4):
    a dashed polyline per swing in the leg's colour."""
    x = np.asarray(x, float)
    sb = SceneBuilder()
    for n, (i, a, b) in enumerate(swing_phases(contact)):
        path = x[a:b + 1, foot_slice(i)]
        if len(path) < 2:
            continue
        idx = tuple(sb.add_points(path))
        sb.prims.append(Primitive(("overlay", "swing", i, n), "polyline", idx, SPACE,
                                  {"fill": LEG_COLOURS[LEGS[i]], "width": 1, "dash": (3, 3)}))
    return sb.array(), _offset(sb.prims, start)


def ghost_plan(model: Model, pose: RobotPose, path: np.ndarray | None = None,
               start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """Another plan's robot (dashed grey, no contact marks) and its CoM path (N, 3), keyed
    apart from the robots of ``robot_scene``."""
    pts, prims = robot_scene(model, [replace(pose, ghost=True, contact=None)], True, False, None, start)
    prims = [_moved(p, key=("overlay", "ghost") + p.key) for p in prims]
    if path is not None and len(path) >= 2:
        sb = SceneBuilder()
        idx = tuple(start + len(pts) + i for i in sb.add_points(np.asarray(path, float).reshape(-1, 3)))
        prims.append(Primitive(("overlay", "ghost", "path"), "polyline", idx, SPACE,
                               {"fill": GHOST_COLOUR, "width": 1, "dash": (2, 2)}))
        pts = np.vstack([pts, sb.array()]) if len(pts) else sb.array()
    return pts, prims


@dataclass(frozen=True)
class Foothold:
    """Where a foot stands in one contact run of a plan (``contacts.planted_feet``): leg
    index ``leg``, the run's knots ``first`` … ``last`` and their times ``t_down`` …
    ``t_up`` s, the foot's ``position`` (3,) world m at the run's planted knot, and the
    terrain feature under it (``Terrain.feature_at``: its index, −1 for none) with its
    ``kind``."""

    leg: int
    first: int
    last: int
    t_down: float
    t_up: float
    position: tuple
    feature: int = -1
    kind: str = ""

    def words(self) -> str:
        """``LF foothold 1.20–1.55 s, on 2 stairs`` (the feature as the Terrain tab lists it)."""
        on = f", on {self.feature + 1} {self.kind}" if self.feature >= 0 else ""
        return f"{LEGS[self.leg]} foothold {self.t_down:.2f}–{self.t_up:.2f} s{on}"


FOOTHOLD_RADIUS = 4.0  # px
FOOTHOLD_OUTLINE = "#263238"
FOOTHOLD_LABEL = "#263238"
LABEL_OFFSET_PX = 15.0  # a time label's centre from its foothold, outward from the body
LABEL_SPACING_PX = 26.0  # labels closer than this (at the zoom) to a label kept are left out
LABEL_CLEAR_PX = 8.0  # … and so are those this close to another foothold's mark
_LABEL_DIRS = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]) / math.sqrt(2.0)  # LF LH RF RH, body


def time_label(t: float) -> str:
    """A foothold's landing time, short: ``0``, ``0.25``, ``1.5`` (s)."""
    return f"{t:.2f}".rstrip("0").rstrip(".")


def foothold_marks(footholds: Sequence[Foothold], terrain=None, px_per_m: float | None = None,
                   yaws=None, start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """A mark at every foothold of a plan, on the ground under it (``ground_under``), in
    the leg's colour, hoverable (``Foothold.words``); with ``px_per_m`` (the view's
    zoom) each also gets its landing time (``time_label``) as a small label
    ``LABEL_OFFSET_PX`` out from the mark, diagonally away from the body (``yaws`` (N,)
    rad, the body's yaw at each foothold; 0 when None), where it keeps clear of the labels
    already placed (earliest first) and of the other marks: more show as the view zooms
    in. A label over a gap's hole is white. The footholds do not move during a replay:
    the last answer is kept while the same footholds, terrain, yaws and zoom are asked
    for (a replay frame then costs only the shift of its indices to ``start``)."""
    zoom = None if px_per_m is None or px_per_m <= 0 else float(px_per_m)
    hit = _FOOTHOLD_CACHE.get("last")
    if hit is not None and hit[0] is footholds and hit[1] is terrain and hit[2] is yaws and hit[3] == zoom:
        pts, prims = hit[4]
    else:
        pts, prims = _foothold_marks(list(footholds), terrain, zoom, yaws)
        _FOOTHOLD_CACHE["last"] = (footholds, terrain, yaws, zoom, (pts, prims))
    return pts.copy(), _offset(prims, start)


_FOOTHOLD_CACHE: dict = {}


def _foothold_marks(fh: list, terrain, zoom: float | None, yaws) -> tuple[np.ndarray, list[Primitive]]:
    sb = SceneBuilder()
    if not fh:
        return sb.array(), []
    xyz = np.array([f.position for f in fh], float).reshape(-1, 3)
    xyz[:, 2] = ground_under(terrain, xyz[:, :2])
    idx = sb.add_points(xyz)
    for n, (f, i) in enumerate(zip(fh, idx)):
        leg = LEGS[f.leg]
        sb.prims.append(Primitive(("overlay", "foothold", n), "mark", (i,), GROUND,
                                  {"fill": LEG_COLOURS[leg], "outline": FOOTHOLD_OUTLINE, "width": 1},
                                  radius=FOOTHOLD_RADIUS, label=f.words()))
    if zoom is None:
        return sb.array(), sb.prims
    m_per_px = 1.0 / zoom
    yaw = np.zeros(len(fh)) if yaws is None else np.asarray(yaws, float).reshape(-1)
    c, s = np.cos(yaw), np.sin(yaw)
    d = _LABEL_DIRS[[f.leg for f in fh]]
    out = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]])
    anchors = xyz[:, :2] + LABEL_OFFSET_PX * m_per_px * out
    # Which labels would crowd which (n × n), and which sit on another foothold's mark.
    crowd = np.linalg.norm(anchors[:, None] - anchors[None], axis=2) < LABEL_SPACING_PX * m_per_px
    on_mark = np.linalg.norm(anchors[:, None] - xyz[None, :, :2], axis=2) < LABEL_CLEAR_PX * m_per_px
    np.fill_diagonal(on_mark, False)
    free = ~on_mark.any(axis=1)
    over_hole = (np.asarray(terrain.in_gap(anchors[:, 0], anchors[:, 1]), bool) if terrain is not None
                 else np.zeros(len(fh), bool))  # white on a gap's dark hole
    taken = np.zeros(len(fh), bool)  # near a label kept
    for n in sorted(range(len(fh)), key=lambda n: (fh[n].t_down, fh[n].leg)):
        if taken[n] or not free[n]:
            continue
        taken |= crowd[n]
        p = sb.add_point([anchors[n, 0], anchors[n, 1], xyz[n, 2]])
        sb.prims.append(Primitive(("overlay", "foothold-time", n), "text", (p,), GROUND,
                                  {"fill": "#ffffff" if over_hole[n] else FOOTHOLD_LABEL,
                                   "font": ("TkDefaultFont", 7)}, text=time_label(fh[n].t_down)))
    return sb.array(), sb.prims


@dataclass(frozen=True)
class OverlayState:
    """What the overlays show at one instant: the robot's CoM ``position`` (3,), ``feet``
    (4, 3) world m, ``forces`` (4, 3) world N, ``contact`` (4,) bool; the whole plan's
    ``x`` (K, 25) and ``contact`` (K, 4) for the swing paths; a ghost robot (with its
    path) of another plan, if any; the plan's ``footholds`` (``Foothold``) with the body's
    yaw at each (``foothold_yaws``, rad); and the ``terrain`` the plan stands on (None:
    flat), under the CoM projection, the support polygon and the footholds."""

    position: tuple
    feet: tuple
    forces: tuple
    contact: tuple
    plan_x: np.ndarray | None = None
    plan_contact: np.ndarray | None = None
    ghost: RobotPose | None = None
    ghost_path: np.ndarray | None = None
    footholds: tuple = ()
    foothold_yaws: np.ndarray | None = None
    terrain: object = None


def overlay_scene(model: Model, state: OverlayState, overlays: Sequence[str], mu: float,
                  force_scale: float | None = None, start: int = 0, pyramid_height: float = PYRAMID_HEIGHT,
                  width_scale: float = 1.0, px_per_m: float | None = None) -> tuple[np.ndarray, list[Primitive]]:
    """The overlays named in ``overlays`` (from ``OVERLAYS``); ``force_scale`` m per N
    (default ``DEFAULT_FORCE_SCALE_BW / (m g)``), pyramids ``pyramid_height`` m tall,
    line widths times ``width_scale`` (``overlay_sizes`` gives the three for a view);
    ``px_per_m`` the view's zoom, for the footholds' time labels (None: no labels)."""
    unknown = [o for o in overlays if o not in OVERLAYS]
    if unknown:
        raise ValueError(f"unknown overlays {unknown}; expected some of {OVERLAYS}")
    scale = DEFAULT_FORCE_SCALE_BW / model.weight if force_scale is None else force_scale
    parts = []
    n = start

    def add(part):
        nonlocal n
        parts.append(part)
        n += len(part[0])

    if "support" in overlays:
        add(support_polygon(state.feet, state.contact, n, state.terrain))
    if "com" in overlays:
        add(com_projection(state.position, n, state.terrain))
    if "footholds" in overlays:
        add(foothold_marks(state.footholds, state.terrain, px_per_m, state.foothold_yaws, n))
    if "swing" in overlays and state.plan_x is not None:
        add(swing_paths(state.plan_x, state.plan_contact, n))
    if "pyramids" in overlays:
        add(friction_pyramids(state.feet, state.contact, mu, height=pyramid_height, start=n))
    if "forces" in overlays:
        add(force_arrows(state.feet, state.forces, scale, n))
    if "ghost" in overlays and state.ghost is not None:
        add(ghost_plan(model, state.ghost, state.ghost_path, n))
    pts = [p for p, _ in parts if len(p)]
    prims = [pr for _, ps in parts for pr in ps]
    if width_scale != 1.0:
        prims = [_moved(p, style={**p.style, "width": max(1, round(p.style["width"] * width_scale))})
                 if "width" in p.style else p for p in prims]
    return (np.vstack(pts) if pts else np.zeros((0, 3))), prims
