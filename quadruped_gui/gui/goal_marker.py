"""The goal marker of the 3D view: a ring and a cross on the ground (z = 0) under the
final CoM position, with a dashed line up to it, drawn over the scene after every
redraw of ``canvas3d.Canvas3D``.

Dragging the marker with the left button (or Shift+left-dragging anywhere in the view)
moves the goal in the ground plane: the pointer's screen motion is taken back onto the
plane z = 0 through the view's matrix (``ground_point``), and the goal's (x, y) follow
it; z and the orientation stay. One drag is one undoable edit ("goal position"); in
live mode (``gui/live.py``) it re-solves once the pointer rests.
"""

from __future__ import annotations

import math
import tkinter as tk
from tkinter import ttk
from typing import Callable

import numpy as np

from ..files.scenario import Pose
from ..scene.scene3d import project
from .document import Document
from .widgets import Tooltip

RING_RADIUS = 0.15  # m, on the ground
CROSS_HALF = 0.22  # m
RING_SEGMENTS = 36
COLOUR = "#c2185b"
HIT_PX = 12.0  # a press this close to the marker's centre (or inside its ring) grabs it
SHIFT_MASK = 0x0001
DECIMALS = 3  # the dragged goal is rounded to mm
TAG = "goal-marker"


def ground_point(matrix: np.ndarray, u: float, v: float, z: float = 0.0) -> np.ndarray | None:
    """The world point (3,) m on the plane ``z`` that the screen point (u, v) px shows
    under the 4×4 world → homogeneous screen ``matrix`` (``View.matrix``), or None when
    the plane is seen edge-on there or lies behind the eye.

    With rows m0, m1, m3 of the matrix and X = (x, y, z, 1): u = m0·X / m3·X and
    v = m1·X / m3·X, two equations linear in (x, y)."""
    m = np.asarray(matrix, float)
    r1 = u * m[3] - m[0]
    r2 = v * m[3] - m[1]
    a = np.array([[r1[0], r1[1]], [r2[0], r2[1]]])
    b = -np.array([r1[2] * z + r1[3], r2[2] * z + r2[3]])
    det = float(np.linalg.det(a))
    scale = float(np.abs(a).max()) ** 2
    if not math.isfinite(det) or abs(det) <= 1e-12 * max(scale, 1e-300):
        return None
    x, y = np.linalg.solve(a, b)
    p = np.array([x, y, z])
    if float(m[3] @ np.append(p, 1.0)) <= 1e-9:  # behind the eye
        return None
    return p


def marker_points(position, radius: float = RING_RADIUS, cross: float = CROSS_HALF,
                  segments: int = RING_SEGMENTS) -> dict[str, np.ndarray]:
    """World points of the marker under ``position`` (3,) m: ``ring`` (segments + 1, 3)
    closed, ``cross`` (4, 3) as two segments, ``stem`` (2, 3) from the ground up to the
    CoM."""
    x, y, z = (float(a) for a in position)
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.column_stack([x + radius * np.cos(a), y + radius * np.sin(a), np.zeros_like(a)])
    crs = np.array([[x - cross, y, 0.0], [x + cross, y, 0.0], [x, y - cross, 0.0], [x, y + cross, 0.0]])
    stem = np.array([[x, y, 0.0], [x, y, z]])
    return {"ring": ring, "cross": crs, "stem": stem}


def _inside(poly: np.ndarray, u: float, v: float) -> bool:
    """Even–odd test of the screen point against a closed polygon (N, 2)."""
    inside = False
    for (x1, y1), (x2, y2) in zip(poly[:-1], poly[1:]):
        if (y1 > v) != (y2 > v) and u < x1 + (v - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


class GoalMarker:
    """The marker on ``canvas3d`` (a ``Canvas3D``) for ``doc``'s goal; ``goal()`` gives
    the pose to draw (the one being typed, else the document's). It shows with the
    robots; a "goal" toggle of its own goes in ``toggles`` (a frame) when given."""

    def __init__(self, canvas3d, doc: Document, goal: Callable[[], Pose] | None = None, toggles=None):
        self.cv, self.doc = canvas3d, doc
        self.goal = goal or (lambda: doc.final)
        self.visible_var = tk.BooleanVar(value=True)
        if toggles is not None:
            b = ttk.Checkbutton(toggles, text="goal", variable=self.visible_var,
                                command=self.cv.request_redraw)
            b.pack(side="left", padx=(0, 3))
            Tooltip(b, "The goal marker: drag it (or Shift+drag anywhere) to move the goal on the ground")
        self._items: dict[str, int] = {}
        self._drawn: dict[int, tuple | None] = {}  # item → (coords, style) last set
        self._ring_uv: np.ndarray | None = None
        self._centre_uv: tuple | None = None
        self._drag: dict | None = None
        self._drags = 0
        self.cv.after_draw.append(self.draw)
        c = self.cv.canvas
        self._tag = f"goalmarker{id(self)}"
        c.bindtags((self._tag,) + tuple(c.bindtags()))
        c.bind_class(self._tag, "<ButtonPress-1>", self._press)
        c.bind_class(self._tag, "<B1-Motion>", self._motion)
        c.bind_class(self._tag, "<ButtonRelease-1>", self._release)

    @property
    def visible(self) -> bool:
        """Shown with the robots (the view's "robot" toggle) unless its own toggle is off."""
        return bool(self.visible_var.get()) and bool(self.cv.show_robot)

    @property
    def dragging(self) -> bool:
        return self._drag is not None

    # Drawing ---------------------------------------------------------------------------
    def draw(self, width: int, height: int) -> None:
        """Draw (or move) the marker for the current view; raised over the scene."""
        c = self.cv.canvas
        if not self.visible or self.cv.view is None:
            for item in self._items.values():
                c.delete(item)
            self._items.clear()
            self._drawn.clear()
            self._ring_uv = self._centre_uv = None
            return
        pts = marker_points(self.goal().position)
        width_px = 3 if self._drag is not None else 2
        shapes = (("ring", 0, len(pts["ring"]), {"fill": COLOUR, "width": width_px}),
                  ("cross1", 0, 2, {"fill": COLOUR, "width": 1}),
                  ("cross2", 2, 4, {"fill": COLOUR, "width": 1}),
                  ("stem", 0, 2, {"fill": COLOUR, "width": 1, "dash": (3, 3)}))
        world = np.vstack([pts["ring"], pts["cross"], pts["stem"]])  # one projection for all
        offsets = {"ring": 0, "cross1": len(pts["ring"]), "cross2": len(pts["ring"]),
                   "stem": len(pts["ring"]) + 4}
        uv_all, _ = project(self.cv.view.matrix(width, height), world)
        self._ring_uv = self._centre_uv = None
        created = False
        for name, a, b, style in shapes:
            uv = uv_all[offsets[name] + a:offsets[name] + b]
            item = self._items.get(name)
            if not np.all(np.isfinite(uv)):
                if item is not None:
                    c.itemconfigure(item, state="hidden")
                    self._drawn[item] = None
                continue
            coords = tuple(round(float(v), 1) for v in uv.ravel())
            if item is None:
                item = self._items[name] = c.create_line(*coords, tags=(TAG,), **style)
                created = True
                self._drawn[item] = (coords, style)
            elif self._drawn.get(item) != (coords, style):
                c.coords(item, *coords)
                c.itemconfigure(item, state="normal", **style)
                self._drawn[item] = (coords, style)
            if name == "ring":
                self._ring_uv = uv
            if name == "stem":
                self._centre_uv = (float(uv[0, 0]), float(uv[0, 1]))
        if created or getattr(self.cv, "restacked", True):  # over the scene (a raise repaints its area)
            c.tag_raise(TAG)

    def hit(self, u: float, v: float) -> bool:
        """True when the screen point (px) is on the marker (inside its ring or near its centre)."""
        if self._centre_uv is None:
            return False
        if math.hypot(u - self._centre_uv[0], v - self._centre_uv[1]) <= HIT_PX:
            return True
        return self._ring_uv is not None and _inside(self._ring_uv, u, v)

    # Dragging --------------------------------------------------------------------------
    def _ground(self, u: float, v: float) -> np.ndarray | None:
        if self.cv.view is None:
            return None
        w, h = self.cv._canvas_size()
        return ground_point(self.cv.view.matrix(w, h), u, v, 0.0)

    def _press(self, event):
        if not self.visible or not (event.state & SHIFT_MASK or self.hit(event.x, event.y)):
            return None  # the view's own left-drag (rotate)
        p0 = self._ground(event.x, event.y)
        if p0 is None:
            return "break"
        self._drags += 1
        self._drag = {"p0": p0, "goal": self.doc.final, "merge": ("goal drag", id(self), self._drags)}
        self.cv.canvas.configure(cursor="fleur")
        return "break"

    def _motion(self, event):
        if self._drag is None:
            return None
        p = self._ground(event.x, event.y)
        if p is not None:
            self.move_by(p - self._drag["p0"])
        return "break"

    def move_by(self, delta) -> bool:
        """During a drag: the goal at the drag's start moved by ``delta`` (x, y[, z]) m on the ground."""
        g = self._drag["goal"]
        x = round(g.position[0] + float(delta[0]), DECIMALS)
        y = round(g.position[1] + float(delta[1]), DECIMALS)
        pose = Pose((x, y, g.position[2]), g.euler_zyx_deg)
        return self.doc.set_pose("final", pose, merge=self._drag["merge"], label="goal position")

    def _release(self, event):
        if self._drag is None:
            return None
        self._motion(event)
        self._drag = None
        self.doc.end_merge()
        self.cv.canvas.configure(cursor="")
        self.cv.request_redraw()
        return "break"
