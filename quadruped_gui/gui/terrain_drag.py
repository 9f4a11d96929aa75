"""Terrain features dragged in the 3D view's top camera (elevation ≥ ``TOP_ELEVATION``):
a left drag on a feature moves it, a drag on one of its dots resizes it (the dot at the
middle of its far edge: its length along its direction; the one on its side: its width),
its start edge staying (``terrain_edit.dragged``). The dots are drawn on the feature's
surface (``terrain_edit.handle_points``: a box's top, not z = 0), and the pointer is taken
back onto the horizontal plane at the height of what it grabbed (the dot's, or the
ground's under the pointer, ``terrain_edit.surface_point``) as the goal marker does
(``goal_marker.ground_point``), so that what is dragged stays under the pointer in the
camera's perspective. One drag is one undoable edit; in live mode it re-solves once the
drag ends.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..scene.scene3d import project
from .document import Document
from .goal_marker import SHIFT_MASK, ground_point
from .terrain_edit import dragged, handle_points, replace_feature, surface_point

TOP_ELEVATION = 80.0  # deg: the camera looks down this steeply or more
DOT_PX = 5.0  # the dots' radius
HIT_PX = 9.0
COLOUR = "#5d4037"
TAG = "terrain-handle"


class TerrainDrag:
    """On ``canvas3d`` for ``doc``'s terrain; ``on_select(i)`` runs when a feature is grabbed
    (the Terrain tab shows it); ``blocked(u, v)`` says the point belongs to another
    handle (the goal marker)."""

    def __init__(self, canvas3d, doc: Document, on_select: Callable[[int], None] | None = None,
                 blocked: Callable[[float, float], bool] | None = None):
        self.cv, self.doc = canvas3d, doc
        self.on_select = on_select or (lambda i: None)
        self.blocked = blocked or (lambda u, v: False)
        self._dots: dict[tuple, int] = {}
        self._dot_uv: dict[tuple, tuple] = {}
        self._drag: dict | None = None
        self._drags = 0
        self.cv.after_draw.append(self.draw)
        c = self.cv.canvas
        self._tag = f"terraindrag{id(self)}"
        c.bindtags((self._tag,) + tuple(c.bindtags()))
        c.bind_class(self._tag, "<ButtonPress-1>", self._press)
        c.bind_class(self._tag, "<B1-Motion>", self._motion)
        c.bind_class(self._tag, "<ButtonRelease-1>", self._release)

    @property
    def active(self) -> bool:
        """The view looks down from the top and shows the ground."""
        v = self.cv.view
        return v is not None and v.elevation >= TOP_ELEVATION and self.cv.show_axes and not self.doc.terrain.is_flat

    @property
    def dragging(self) -> bool:
        return self._drag is not None

    # Drawing ---------------------------------------------------------------------------
    def draw(self, width: int, height: int) -> None:
        """The dots of every feature's handles (top camera only), over the scene."""
        c = self.cv.canvas
        want: dict[tuple, tuple] = {}
        if self.active:
            terrain = self.doc.terrain
            keys, pts = [], []
            for i in range(len(terrain.features)):
                for name, xyz in handle_points(terrain, i).items():
                    if name == "move":
                        continue
                    keys.append((i, name))
                    pts.append(xyz)
            if pts:
                uv, _ = project(self.cv.view.matrix(width, height), np.array(pts))
                for key, (u, v) in zip(keys, uv):
                    if math.isfinite(u) and math.isfinite(v):
                        want[key] = (round(float(u), 1), round(float(v), 1))
        for key in [k for k in self._dots if k not in want]:
            c.delete(self._dots.pop(key))
        created = False
        for key, (u, v) in want.items():
            coords = (u - DOT_PX, v - DOT_PX, u + DOT_PX, v + DOT_PX)
            item = self._dots.get(key)
            if item is None:
                self._dots[key] = c.create_rectangle(*coords, fill="#ffffff", outline=COLOUR, width=2, tags=(TAG,))
                created = True
            elif self._dot_uv.get(key) != (u, v):
                c.coords(item, *coords)
        self._dot_uv = want
        if want and (created or getattr(self.cv, "restacked", True)):
            c.tag_raise(TAG)

    def hit(self, u: float, v: float) -> tuple | None:
        """(feature index, handle name) under the screen point, or None: a dot first,
        then the topmost feature (the last in the list) whose footprint holds it."""
        if not self.active:
            return None
        best, best_d = None, HIT_PX
        for key, (du, dv) in self._dot_uv.items():
            d = math.hypot(u - du, v - dv)
            if d <= best_d:
                best, best_d = key, d
        if best is not None:
            return best
        p = self._surface(u, v)
        if p is None:
            return None
        feats = self.doc.terrain.features
        for i in reversed(range(len(feats))):
            if bool(feats[i].contains(p[0], p[1])):
                return i, "move"
        return None

    # Dragging --------------------------------------------------------------------------
    def _ground(self, u: float, v: float, z: float = 0.0) -> np.ndarray | None:
        """The world point on the plane at height ``z`` (m) under the screen point."""
        w, h = self.cv._canvas_size()
        return ground_point(self.cv.view.matrix(w, h), u, v, z)

    def _surface(self, u: float, v: float) -> np.ndarray | None:
        """The point of the ground drawn (the features' tops) under the screen point."""
        return surface_point(self.doc.terrain, lambda z: self._ground(u, v, z))

    def _press(self, event):
        if event.state & SHIFT_MASK or self.blocked(event.x, event.y):
            return None
        grab = self.hit(event.x, event.y)
        if grab is None:
            return None  # the view's own left-drag
        i, name = grab
        # The plane the drag runs in: the dot's height, or the ground's under the pointer.
        z = handle_points(self.doc.terrain, i)[name][2] if name != "move" else None
        p0 = self._surface(event.x, event.y) if z is None else self._ground(event.x, event.y, z)
        if p0 is None:
            return None
        self._drags += 1
        self._drag = {"i": i, "handle": name, "p0": p0, "z": float(p0[2]), "terrain": self.doc.terrain,
                      "merge": ("terrain drag", id(self), self._drags)}
        self.on_select(i)
        self.cv.canvas.configure(cursor="fleur" if name == "move" else "sizing")
        return "break"

    def _motion(self, event):
        if self._drag is None:
            return None
        p = self._ground(event.x, event.y, self._drag["z"])
        if p is not None:
            self.drag_to(p)
        return "break"

    def drag_to(self, p) -> bool:
        """During a drag: the grabbed feature as the drag from its start to ``p`` (x, y) m makes it."""
        d = self._drag
        t0 = d["terrain"]
        f0 = t0.features[d["i"]]
        f = dragged(f0, d["handle"], d["p0"][:2], p[:2])
        what = "move" if d["handle"] == "move" else "resize"
        return self.doc.set_terrain(replace_feature(t0, d["i"], f), f"{what} feature {d['i'] + 1}", merge=d["merge"])

    def _release(self, event):
        if self._drag is None:
            return None
        self._motion(event)
        self._drag = None
        self.doc.end_merge()
        self.cv.canvas.configure(cursor="")
        self.cv.request_redraw()
        return "break"
