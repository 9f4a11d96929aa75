"""The 3D view widget: a Tk canvas that draws the display-free scene of ``scene3d``."""

from __future__ import annotations

import logging
import math
import time
import tkinter as tk
from tkinter import ttk
from dataclasses import replace
from typing import Sequence

import numpy as np

from .scene.scene3d import (BACKGROUND, OverlayState, Primitive, RobotPose, View, fitted_view, overlay_scene,
                            overlay_sizes, force_scale_text, paint_order, project, robot_scene, static_scene)
from .scene.terrain_scene import terrain_scene
from .srbd import Model
from .terrain import FLAT, Terrain

log = logging.getLogger(__name__)

# --------------------------------------------------------------------------------------
# The canvas widget.

AXIS_RANGE = (5.0, 100.0)
#: Camera presets: (azimuth, elevation) deg. "front" looks along −x at the robot's face;
#: "top" looks down with x to the right and y up, as a map (the examples walk along +x).
PRESETS = {"3D": (-35.0, 22.0), "top": (90.0, 90.0), "side": (-90.0, 0.0), "front": (0.0, 0.0)}


MAX_HIDDEN = 200  # canvas items kept hidden for primitives that may come back


def restack_moves(old: Sequence[int], new: Sequence[int]) -> list[tuple[int, int | None]]:
    """The fewest restacks that turn the stacking ``old`` (bottom to top) into ``new``:
    (item, the item to go just above, or None: to the bottom), in order. The items of
    ``new`` on a longest run kept in ``old``'s order stay; each other item goes just above
    its predecessor in ``new``. Items not in ``old`` (new ones, created on top) move too."""
    where = {item: n for n, item in enumerate(old)}
    seq = [(where[item], k) for k, item in enumerate(new) if item in where]
    # Longest increasing subsequence of the old positions (patience sorting).
    tails: list[int] = []  # tails[j]: index into seq ending the best run of length j+1
    back = [-1] * len(seq)
    for j, (pos, _) in enumerate(seq):
        lo, hi = 0, len(tails)
        while lo < hi:
            mid = (lo + hi) // 2
            if seq[tails[mid]][0] < pos:
                lo = mid + 1
            else:
                hi = mid
        back[j] = tails[lo - 1] if lo else -1
        if lo == len(tails):
            tails.append(j)
        else:
            tails[lo] = j
    keep = set()
    j = tails[-1] if tails else -1
    while j >= 0:
        keep.add(seq[j][1])
        j = back[j]
    if len(keep) == len(new) and len(old) == len(new):
        return []
    return [(item, new[k - 1] if k else None) for k, item in enumerate(new) if k not in keep]


class Canvas3D:
    """The 3D view: a ``tk.Canvas`` with a hover line below it, inside ``self.frame``.

    State: axis ``ranges`` (3,) m, visibility flags, the robot ``model``, the robots to
    draw (``RobotPose``) and an optional CoM path (N, 3) world m. Changes schedule one
    redraw at idle time; ``draw()`` paints immediately and returns its duration (s).
    """

    def __init__(self, parent, model: Model, width: int = 760, height: int = 640):
        self.frame = ttk.Frame(parent)
        self.canvas = tk.Canvas(self.frame, width=width, height=height, background=BACKGROUND,
                                highlightthickness=0)
        self.canvas.grid(row=0, column=0, sticky="nsew")
        self.hint = ""  # shown in the hover line while no point is under the pointer
        self.hover_var = tk.StringVar(value="")
        self.hover = ttk.Label(self.frame, textvariable=self.hover_var, anchor="w")
        self.hover.grid(row=1, column=0, sticky="ew")
        # A line longer than the view wraps instead of being cut (a narrow window).
        self.hover.bind("<Configure>", lambda e: self.hover.configure(wraplength=max(e.width - 4, 100)), add="+")
        self.frame.rowconfigure(0, weight=1)
        self.frame.columnconfigure(0, weight=1)

        self.model = model
        self.ranges = (5.0, 5.0, 2.0)
        self.show_axes = True
        self.show_robot = True
        self.show_points = True
        self.sensitivity = "normal"
        self.terrain: Terrain = FLAT  # its features drawn on the ground (with the axes)
        self.robots: list[RobotPose] = []
        self.path: np.ndarray | None = None
        self.path_current = True
        # Overlays (scene3d.overlay_scene) drawn over the robots: which, at what state.
        self.overlays: tuple[str, ...] = ()
        self.overlay_state: OverlayState | None = None
        self.overlay_mu = 1.0
        self.force_scale: float | None = None
        self.legend = ""  # text in the canvas's lower left corner (the force arrows' scale)
        self._legend_item = None
        self.view: View | None = None  # fitted at the first draw
        self._auto_view = True  # refit on resize until the user moves the view
        self._fitted = False  # the view frames the content ("fit"): refit it on resize
        self.frame_points = np.zeros((0, 3))  # what "fit" frames besides the robots and the path
        self.user_moved = False  # the user rotated, panned or zoomed since the last fit
        self._items: dict[tuple, int] = {}
        self._coords: dict[int, tuple] = {}
        self._styles: dict[int, dict] = {}
        self._order: list[int] = []
        self.restacked = False  # the last draw created or restacked items (what is drawn over them rises)
        self.raises = 0  # items restacked, all draws (a draw that changes nothing restacks none)
        self._legend_shown: tuple | None = None
        self._hidden: dict[tuple, int] = {}  # items hidden, by key, for primitives that may come back
        self._flags: tuple | None = None  # what the last draw showed (axes, robot, points, overlays, robots)
        self._static: tuple | None = None
        self._hover_pts: tuple | None = None
        self._pending = None
        self._drag = None
        self._size = (width, height)
        self.frame_times: list[float] = []
        self.after_draw: list = []  # fn(width, height) px, run after each draw (overlays of canvas items)
        self._bind()

    # Public API ------------------------------------------------------------------------
    def set_model(self, model: Model) -> None:
        self.model = model
        self.request_redraw()

    def set_robots(self, robots: Sequence[RobotPose], path: np.ndarray | None = None,
                   path_current: bool = True) -> None:
        self.robots = list(robots)
        self.path = path
        self.path_current = path_current
        self.request_redraw()

    def set_overlays(self, overlays: Sequence[str], state: OverlayState | None, mu: float = 1.0,
                     force_scale: float | None = None, legend: str = "") -> None:
        """Draw ``overlays`` (``scene3d.OVERLAYS`` names) of ``state`` (None: none) at the
        next draw, with ``legend`` in the lower left corner. ``force_scale`` None: the
        arrows, pyramids and line widths follow the view's zoom (``overlay_sizes``) and
        the legend says the arrows' scale."""
        self.overlays = tuple(overlays)
        self.overlay_state = state
        self.overlay_mu = float(mu)
        self.force_scale = force_scale
        self.legend = legend
        self.request_redraw()

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw ``terrain``'s features (its faces join the static part of the scene: built
        again only when the terrain, the ranges or the axes toggle change)."""
        if terrain != self.terrain:
            self.terrain = terrain
            self._static = None
            self.request_redraw()

    def set_ranges(self, ranges: Sequence[float]) -> None:
        ranges = tuple(float(r) for r in ranges)
        if ranges != self.ranges:
            self.ranges = ranges
            self._static = None
            self.reset_view()

    def set_visibility(self, axes: bool | None = None, robot: bool | None = None,
                       points: bool | None = None) -> None:
        if axes is not None and axes != self.show_axes:
            self.show_axes = bool(axes)
            self._static = None
        if robot is not None:
            self.show_robot = bool(robot)
        if points is not None:
            self.show_points = bool(points)
        self.request_redraw()

    def reset_view(self) -> None:
        w, h = self._canvas_size()
        self.view = fitted_view(self.ranges, w, h)
        self._auto_view = True
        self._fitted = False
        self._size = (w, h)
        self.request_redraw()

    def content_points(self) -> np.ndarray:
        """(N, 3) world points of the robots and the path (what "fit" frames)."""
        pts = []
        for r in self.robots:
            pts.append(np.asarray(r.position, float).reshape(1, 3))
            pts.append(np.asarray(r.feet, float).reshape(-1, 3))
        if self.path is not None:
            pts.append(np.asarray(self.path, float).reshape(-1, 3))
        if len(self.frame_points):
            pts.append(np.asarray(self.frame_points, float).reshape(-1, 3))
        if not pts:
            return np.zeros((0, 3))
        pts = np.vstack(pts)
        half = np.array([max(self.model.body_size) / 2.0] * 3)
        return np.vstack([pts - half, pts + half])

    def fit(self, preset: str | None = None) -> None:
        """Frame the robots and the path (keeping the direction, or taking a preset's)."""
        w, h = self._canvas_size()
        az, el = PRESETS[preset] if preset else ((self.view.azimuth, self.view.elevation) if self.view
                                                 else PRESETS["3D"])
        self._fit_to(w, h, az, el)
        self._auto_view = False
        self.user_moved = False
        self.request_redraw()

    def _fit_to(self, w: int, h: int, azimuth: float | None = None, elevation: float | None = None) -> None:
        """The robots and the path framed on a canvas of w × h px (the view's direction kept)."""
        az = self.view.azimuth if azimuth is None else azimuth
        el = self.view.elevation if elevation is None else elevation
        pts = self.content_points()
        self.view = fitted_view(self.ranges, w, h, azimuth=az, elevation=el,
                                focus=pts if len(pts) else None)
        self._fitted = True  # until another kind of view is set
        self._size = (w, h)

    def fit_unless_moved(self) -> bool:
        """A new plan: "fit" again unless the user moved the camera since the last fit."""
        if self.user_moved:
            return False
        self.fit()
        return True

    def look_from(self, preset: str) -> None:
        """A camera preset ("3D", "top", "side", "front") over the whole world box."""
        az, el = PRESETS[preset]
        w, h = self._canvas_size()
        self.view = fitted_view(self.ranges, w, h, azimuth=az, elevation=el)
        self._auto_view = False
        self._fitted = False
        self.request_redraw()

    def follow(self, position) -> None:
        """Keep the view's direction and zoom, centred on ``position`` (3,) world m."""
        if self.view is None:
            return
        self.view = replace(self.view, target=tuple(float(a) for a in position), pan=(0.0, 0.0))
        self._auto_view = False
        self._fitted = False

    def set_view(self, view: View) -> None:
        self.view = view
        self._auto_view = False
        self._fitted = False
        self.request_redraw()

    def request_redraw(self) -> None:
        if self._pending is None:
            self._pending = self.canvas.after_idle(self._idle_draw)

    def cancel_pending(self) -> None:
        if self._pending is not None:
            try:
                self.canvas.after_cancel(self._pending)
            except Exception:  # the canvas may already be gone
                pass
            self._pending = None

    # Drawing ---------------------------------------------------------------------------
    def _canvas_size(self) -> tuple[int, int]:
        w, h = self.canvas.winfo_width(), self.canvas.winfo_height()
        if w <= 1 or h <= 1:
            w, h = int(self.canvas["width"]), int(self.canvas["height"])
        return w, h

    def _idle_draw(self) -> None:
        self._pending = None
        self.draw()

    def draw(self) -> float:
        """Paint the scene now; returns the seconds it took (projection + Tk calls)."""
        t0 = time.perf_counter()
        w, h = self._canvas_size()
        if self.view is None or (self._auto_view and (w, h) != self._size):
            self.view = fitted_view(self.ranges, w, h)
            self._size = (w, h)
        elif self._fitted and not self.user_moved and (w, h) != self._size:
            self._fit_to(w, h)  # the panes took their sizes after the fit: frame it again
        if self._static is None:
            spts, sprims = static_scene(self.ranges, self.show_axes)
            if self.show_axes and not self.terrain.is_flat:
                tpts, tprims = terrain_scene(self.terrain, start=len(spts))
                spts, sprims = np.vstack([spts, tpts]), sprims + tprims
            self._static = spts, sprims
        spts, sprims = self._static
        rpts, rprims = robot_scene(self.model, self.robots, self.show_robot, self.show_points,
                                   self.path, start=len(spts), path_current=self.path_current)
        pts = np.vstack([spts, rpts]) if len(rpts) else spts
        prims = sprims + rprims
        if self.overlays and self.overlay_state is not None:
            sizes = self.overlay_sizes()
            opts, oprims = overlay_scene(self.model, self.overlay_state, self.overlays, self.overlay_mu,
                                         sizes.force_scale, start=len(pts), pyramid_height=sizes.pyramid_height,
                                         width_scale=sizes.width_scale, px_per_m=self.view.zoom)
            if len(opts):
                pts = np.vstack([pts, opts])
                prims = prims + oprims
        if len(pts):
            uv, depth = project(self.view.matrix(w, h), pts)
        else:
            uv, depth = np.zeros((0, 2)), np.zeros(0)
        above = bool(self.view.eye()[2] > 0.0)
        if not above:  # seen from below, the terrain (drawn last) lets the robot show through
            prims = [replace(p, style={**p.style, "stipple": "gray25"}) if p.kind == "polygon" else p
                     for p in prims]
        order = paint_order(prims, depth, above)
        self._sync(prims, uv, depth, order)
        self._draw_legend(h)
        for fn in self.after_draw:
            fn(w, h)
        hover = [(uv[pr.idx[0]], pts[pr.idx[0]], pr.label) for pr in prims if pr.label]
        self._hover_pts = hover
        dt = time.perf_counter() - t0
        self.frame_times.append(dt)
        if len(self.frame_times) > 1000:
            del self.frame_times[:500]
        return dt

    def _sync(self, prims, uv, depth, order) -> None:
        """The canvas items made to show ``prims`` in ``order``: each kept item moved
        (``coords``) or restyled only when that changed, new ones created, gone ones
        deleted, and only the items whose place in the stacking changed restacked (every
        Tk call repaints the item's area at idle time)."""
        c = self.canvas
        call, path = c.tk.call, c._w
        seen = set()
        ids = []
        created = False
        geometry = self._frame_geometry(uv)
        for n in order:
            pr = prims[n]
            item = self._items.get(pr.key)
            if item is None and pr.key in self._hidden:  # back: shown again (its style differs)
                item = self._items[pr.key] = self._hidden.pop(pr.key)
            coords, style = geometry(pr)
            if item is None:
                item = self._create(pr.kind, coords, style)
                self._items[pr.key] = item
                self._coords[item] = coords
                self._styles[item] = style
                created = True
            else:
                if coords != self._coords[item]:
                    if coords:
                        call(path, "coords", item, *coords)
                    self._coords[item] = coords
                if style != self._styles[item]:
                    c.itemconfigure(item, **style)
                    self._styles[item] = style
            seen.add(pr.key)
            ids.append(item)
        # Items not drawn this frame while the view shows the same things (a foot's contact
        # mark or force arrow in swing) are hidden and set aside, to be shown again later,
        # not deleted and created anew. Those a toggle (axes, robot, overlays) took away,
        # the overlays set aside at a toggle, and all when many: deleted.
        flags = (self.show_axes, self.show_robot, self.show_points, tuple(sorted(self.overlays)),
                 len(self.robots))
        gone = [k for k in self._items if k not in seen]
        toggled = flags != self._flags
        self._flags = flags
        drop = gone if toggled or len(gone) + len(self._hidden) > MAX_HIDDEN else []
        if toggled:
            drop = drop + [k for k in self._hidden if k[:1] == ("overlay",)]
        elif len(self._hidden) + len(gone) > MAX_HIDDEN:
            drop = drop + list(self._hidden)
        for key in drop:
            item = self._items.pop(key, None) or self._hidden.pop(key)
            c.delete(item)
            self._coords.pop(item, None)
            self._styles.pop(item, None)
        for key in gone:
            if key not in self._items:
                continue
            item = self._hidden[key] = self._items.pop(key)
            if self._styles[item].get("state") != "hidden":
                call(path, "itemconfigure", item, "-state", "hidden")
                self._styles[item] = {**self._styles[item], "state": "hidden"}
        moved = restack_moves(self._order, ids)
        for item, below in moved:
            if below is None:
                call(path, "lower", item)
            else:
                call(path, "raise", item, below)
        self.raises += len(moved)
        self._order = ids
        self.restacked = created or bool(moved)  # the items drawn over the scene go back on top

    @staticmethod
    def _frame_geometry(uv):
        """``geometry(pr)`` → (coords, style) of one primitive under the projection
        ``uv`` (N, 2): rounded and checked for all points at once."""
        finite = np.isfinite(uv).all(axis=1).tolist()
        raw = uv.tolist()
        rounded = np.round(uv, 1).tolist()

        def geometry(pr: Primitive) -> tuple[tuple, dict]:
            style = dict(pr.style)
            idx = pr.idx
            if not all([finite[i] for i in idx]):
                style["state"] = "hidden"
                return (), style
            style["state"] = "normal"
            if pr.kind in ("point", "mark"):
                u, v = raw[idx[0]]
                r = pr.radius
                coords = (round(u - r, 1), round(v - r, 1), round(u + r, 1), round(v + r, 1))
            else:
                coords = tuple([a for i in idx for a in rounded[i]])
            if pr.kind == "text":
                style["text"] = pr.text
            elif pr.kind == "polygon":
                style.setdefault("stipple", "")
            return coords, style

        return geometry

    def overlay_sizes(self):
        """``scene3d.OverlaySizes`` of the view shown (``force_scale`` as set, if set)."""
        sizes = overlay_sizes(self.view.zoom if self.view is not None else 100.0, self.model.weight)
        if self.force_scale is not None:
            sizes = replace(sizes, force_scale=self.force_scale)
        return sizes

    def shown_legend(self) -> str:
        """The legend drawn: ``legend``, and the force arrows' scale when it follows the view."""
        parts = [self.legend] if self.legend else []
        if "forces" in self.overlays and self.overlay_state is not None and self.force_scale is None:
            parts.append(force_scale_text(self.overlay_sizes().force_scale, self.model.weight))
        return " · ".join(parts)

    def _draw_legend(self, h: int) -> None:
        c = self.canvas
        legend = self.shown_legend()
        if not legend:
            if self._legend_item is not None:
                c.delete(self._legend_item)
                self._legend_item = None
            return
        if self._legend_item is None:
            self._legend_item = c.create_text(8, h - 6, anchor="sw", text=legend, fill="#263238",
                                              font=("TkDefaultFont", 9))
            self._legend_shown = (h, legend)
            return
        if self._legend_shown != (h, legend):
            c.coords(self._legend_item, 8, h - 6)
            c.itemconfigure(self._legend_item, text=legend)
            self._legend_shown = (h, legend)
        if self.restacked:
            c.tag_raise(self._legend_item)

    def _create(self, kind: str, coords: tuple, style: dict) -> int:
        c = self.canvas
        coords = coords or (0, 0, 0, 0)
        if kind in ("line", "polyline"):
            return c.create_line(*coords, **style)
        if kind in ("point", "mark"):
            return c.create_oval(*coords, **style)
        if kind == "text":
            return c.create_text(*coords[:2], **style)
        if kind == "polygon":
            return c.create_polygon(*coords, **style)
        raise ValueError(kind)

    # Mouse -----------------------------------------------------------------------------
    def _bind(self) -> None:
        c = self.canvas
        right = "2" if c.tk.call("tk", "windowingsystem") == "aqua" else "3"
        c.bind("<ButtonPress-1>", self._press)
        c.bind("<B1-Motion>", self._rotate_drag)
        c.bind(f"<ButtonPress-{right}>", self._press)
        c.bind(f"<B{right}-Motion>", self._pan_drag)
        c.bind(f"<Double-Button-{right}>", lambda e: self.reset_view())
        c.bind("<MouseWheel>", lambda e: self._zoom(e, 1 if e.delta > 0 else -1))
        c.bind("<Button-4>", lambda e: self._zoom(e, 1))
        c.bind("<Button-5>", lambda e: self._zoom(e, -1))
        c.bind("<Motion>", self._motion)
        c.bind("<Leave>", lambda e: self.hover_var.set(self.hint))
        c.bind("<Configure>", lambda e: self.request_redraw())

    def _press(self, event) -> None:
        self._drag = (event.x, event.y)

    def _rotate_drag(self, event) -> None:
        if self._drag is None or self.view is None:
            self._drag = (event.x, event.y)
            return
        dx, dy = event.x - self._drag[0], event.y - self._drag[1]
        self._drag = (event.x, event.y)
        self.set_view(self.view.rotated(dx, dy, self.sensitivity))
        self.user_moved = True

    def _pan_drag(self, event) -> None:
        if self._drag is None or self.view is None:
            self._drag = (event.x, event.y)
            return
        dx, dy = event.x - self._drag[0], event.y - self._drag[1]
        self._drag = (event.x, event.y)
        self.set_view(self.view.panned(dx, dy, self.sensitivity))
        self.user_moved = True

    def _zoom(self, event, notches: int) -> None:
        if self.view is None:
            return
        self.set_view(self.view.zoomed(notches, at=(event.x, event.y), size=self._canvas_size(),
                                       sensitivity=self.sensitivity))
        self.user_moved = True

    def set_hint(self, text: str) -> None:
        self.hint = text
        self.hover_var.set(text)

    def _motion(self, event) -> None:
        self.hover_var.set(self.hover_text(event.x, event.y) or self.hint)

    def hover_text(self, x: float, y: float, tolerance: float = 7.0) -> str:
        """World coordinates of the labelled point nearest the screen point, if close."""
        if not self._hover_pts:
            return ""
        best, best_d = None, tolerance
        for uv, world, label in self._hover_pts:
            if not np.all(np.isfinite(uv)):
                continue
            d = math.hypot(uv[0] - x, uv[1] - y)
            if d <= best_d:
                best, best_d = (world, label), d
        if best is None:
            return ""
        (wx, wy, wz), label = best
        return f"{label}: x = {wx:.3f}  y = {wy:.3f}  z = {wz:.3f} m"

    def screen_of(self, world_point) -> tuple[float, float]:
        """Screen position (px) of a world point under the current view."""
        w, h = self._canvas_size()
        uv, _ = project(self.view.matrix(w, h), np.asarray(world_point, float).reshape(1, 3))
        return float(uv[0, 0]), float(uv[0, 1])
