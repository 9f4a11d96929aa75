"""The 3D view: its strip (sensitivity, axis ranges, what is shown, camera presets,
fit, follow) over the ``canvas3d.Canvas3D`` widget.

Before a replay it previews the edited scenario: the start pose (solid), the goal
(grey), and the plan's CoM path, orange while the plan is current and grey when it
is for earlier edits. During a replay ``show_frame(t)`` draws the plan at time t, with the overlays chosen
in the strip's "overlays" menu (``overlay_vars``, names of ``scene3d.OVERLAYS``): force
arrows (their scale in the canvas's corner), friction pyramids, support polygon, CoM
ground projection, swing-foot paths, the plan's footholds, and a ghost of the plan the last solve replaced
(``doc.previous_plan``).
"""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk

import numpy as np

from .logic import parse_number
from ..canvas3d import AXIS_RANGE, PRESETS, Canvas3D
from ..errors import InputError
from ..files.scenario import Pose
from ..scene.sampler import overlay_state_at
from ..scene.scene3d import OVERLAYS, RobotPose
from ..scene.terrain_scene import terrain_scene
from ..srbd import Model
from .background import plan_validated
from .document import Document
from .goal_marker import GoalMarker
from .terrain_drag import TerrainDrag
from .widgets import ERROR_COLOUR, INFO_COLOUR, Tooltip

OVERLAY_LABELS = {"forces": "force arrows", "pyramids": "friction pyramids", "support": "support polygon",
                  "com": "CoM ground projection", "swing": "swing-foot paths",
                  "footholds": "footholds (where each foot stands)", "ghost": "ghost of the previous plan"}
STATUS_MS = 10_000  # how long a status message (an export written) stays in the hint line
HINT = "drag rotates · right-drag pans · wheel zooms · double right-click resets · drag the goal ring"  # one line at 1024 px
TERRAIN_HINT = "terrain: {n} (Terrain tab) · top view: drag a feature, or its dots to resize · wheel zooms"


def fitted_ranges(points: np.ndarray) -> tuple[float, float, float]:
    """Axis ranges that hold ``points`` (N, 3) with a metre to spare: at least 5 m, in
    steps of 5 m, at most the largest range."""
    need = np.maximum(5.0, np.ceil((np.asarray(points, float).max(axis=0) + 1.0) / 5.0) * 5.0)
    return tuple(float(v) for v in np.minimum(need, AXIS_RANGE[1]))


class ViewPanel:
    """In ``self.frame``: the strip (``self.strip``: ranges, what is shown, then
    ``self.overlays`` for more toggles), the camera row (``self.camera``), and the canvas
    (``self.canvas3d``) with its line of hints, hover readouts and range errors."""

    def __init__(self, parent, doc: Document, width: int = 640, height: int = 480):
        self.doc = doc
        self.frame = ttk.Frame(parent)
        strip = ttk.Frame(self.frame)
        strip.pack(fill="x")
        self.range_vars: list[tk.StringVar] = []
        for axis in "XYZ":
            ttk.Label(strip, text=axis).pack(side="left")
            var = tk.StringVar(value="5")
            sp = ttk.Spinbox(strip, from_=AXIS_RANGE[0], to=AXIS_RANGE[1], increment=5, width=3,
                             textvariable=var, command=self.ranges_changed)
            sp.pack(side="left", padx=(1, 3))
            sp.bind("<Return>", lambda e: self.ranges_changed())
            sp.bind("<FocusOut>", lambda e: self.ranges_changed())
            self.range_vars.append(var)
        ttk.Label(strip, text="m").pack(side="left", padx=(0, 6))
        self.axes_var = tk.BooleanVar(value=True)
        self.robot_var = tk.BooleanVar(value=True)
        self.points_var = tk.BooleanVar(value=True)
        for text, var in (("axes+terrain", self.axes_var), ("robot", self.robot_var), ("points", self.points_var)):
            ttk.Checkbutton(strip, text=text, variable=var, command=self.visibility_changed).pack(
                side="left", padx=(0, 3))
        self.strip = strip
        # Camera: presets, fit, follow; room after them for overlay toggles.
        self.camera = ttk.Frame(self.frame)
        self.camera.pack(fill="x", pady=(2, 0))
        ttk.Label(self.camera, text="view").pack(side="left", padx=(0, 3))
        for name in PRESETS:
            b = ttk.Button(self.camera, text=name, style="Small.TButton", width=len(name) + 1,
                           command=lambda n=name: self.look_from(n))
            b.pack(side="left")
            Tooltip(b, f"View from the {name} (over the whole world box)" if name != "3D"
                    else "The start view (over the whole world box)")
        b = ttk.Button(self.camera, text="fit", style="Small.TButton", width=4, command=self.fit)
        b.pack(side="left", padx=(4, 0))
        Tooltip(b, "Frame the robots, the path and the terrain")
        self.follow_var = tk.BooleanVar(value=False)
        b = ttk.Checkbutton(self.camera, text="follow", variable=self.follow_var)
        b.pack(side="left", padx=(6, 0))
        Tooltip(b, "During the replay, keep the robot in the middle of the view")
        ttk.Label(self.camera, text="sensitivity").pack(side="left", padx=(10, 2))
        self.sensitivity_var = tk.StringVar(value="normal")
        cb = ttk.Combobox(self.camera, values=("low", "normal", "high"), textvariable=self.sensitivity_var,
                          width=6, state="readonly")
        cb.pack(side="left")
        cb.bind("<<ComboboxSelected>>", lambda e: setattr(self.canvas3d, "sensitivity",
                                                          self.sensitivity_var.get()))
        Tooltip(cb, "How far the view turns, pans and zooms per pixel of drag or wheel notch")
        self.overlays = ttk.Frame(self.strip)  # toggles of what is drawn over the robot
        self.overlays.pack(side="left", padx=(6, 0))
        self.overlay_vars = {name: tk.BooleanVar(value=False) for name in OVERLAYS}
        # A plain menubutton: narrower than ttk's (the strip must fit a 1024 px window).
        self.overlay_button = tk.Menubutton(self.overlays, text="overlays ▾", relief="raised", borderwidth=1,
                                            padx=3, pady=1, font=("TkDefaultFont", 9), indicatoron=False,
                                            background="#dcdad5", activebackground="#eeebe7", highlightthickness=0)
        menu = self.overlay_menu = tk.Menu(self.overlay_button, tearoff=False)
        self.fill_overlay_menu(menu)
        self.overlay_button["menu"] = menu
        self.overlay_button.pack(side="left")
        Tooltip(self.overlay_button, "Draw over the replayed robot: forces, friction pyramids, support "
                                     "polygon, CoM projection, swing paths, footholds, the previous plan")
        self.range_error = tk.StringVar()  # shown in the line under the canvas

        self.canvas3d = Canvas3D(self.frame, doc.model, width=width, height=height)
        self.canvas3d.frame.pack(fill="both", expand=True)
        self.canvas3d.ranges = (5.0, 5.0, 5.0)
        self.canvas3d.set_terrain(doc.terrain)
        self.canvas3d.set_hint(self.default_hint())
        self._status_job = None
        self.replaying = False
        self._t: float | None = None  # the time of the frame shown
        self._preview = {"initial": doc.initial, "final": doc.final}
        self._preview_model: Model | None = None
        self.goal_marker = GoalMarker(self.canvas3d, doc, goal=lambda: self._preview["final"])
        # In the top camera a feature drags, its dots resize it (the goal marker keeps its own).
        self.terrain_drag = TerrainDrag(self.canvas3d, doc, blocked=self.goal_marker.hit)
        self._fitted_plan = None  # the plan the view was last fitted to
        self._plan_points = None  # (plan, its path and feet (N, 3)) for "fit"
        self._terrain_points = None  # (terrain, the corners of its faces (N, 3)) for "fit"
        doc.subscribe(self._changed)
        self.fit_ranges(shrink=True)
        self.show_preview()
        self.frame.after_idle(self._first_fit)

    def _first_fit(self) -> None:
        """The first view frames the robot and its goal (not the whole world box)."""
        if not self.canvas3d.user_moved:
            self.canvas3d.fit()

    # Document → view -------------------------------------------------------------------
    def default_hint(self) -> str:
        """The hint line: the mouse's gestures (with terrain: where it is edited and how
        it is dragged)."""
        terrain = self.doc.terrain
        n = len(terrain.features)
        return HINT if terrain.is_flat else TERRAIN_HINT.format(n=f"{n} feature" + ("s" if n != 1 else ""))

    def _changed(self, changes) -> None:
        if "loaded" in changes or "terrain" in changes:
            self.canvas3d.set_terrain(self.doc.terrain)
            self._terrain_points = None
            if not self.range_error.get() and self._status_job is None:
                self.canvas3d.set_hint(self.default_hint())
        if "poses" in changes or "loaded" in changes:
            self._preview = {"initial": self.doc.initial, "final": self.doc.final}
        if "model" in changes:
            self._preview_model = None
            self.canvas3d.set_model(self.doc.model)
        if "loaded" in changes:
            self.fit_ranges(shrink=True)
        elif "poses" in changes or ("terrain" in changes and not self.terrain_drag.dragging):
            self.fit_ranges(shrink=False)  # (not during a drag: a new range would move the camera)
        if not self.replaying:
            self.show_preview()
        plan = self.doc.plan
        if "plan" in changes and plan is not None and plan is not self._fitted_plan:
            self._fitted_plan = plan
            self._update_frame_points()
            self.canvas3d.fit_unless_moved()  # a new plan is framed unless the user moved the camera

    def _update_frame_points(self) -> None:
        """What "fit" frames: the start and the goal (bodies and feet standing), the
        terrain's features, and the plan's whole path and every foot position along it."""
        model = self._preview_model or self.doc.model
        pts = []
        for pose in (self._preview["initial"], self._preview["final"]):
            r = RobotPose.standing(model, pose.position, pose.quat)
            pts += [np.asarray(r.position, float).reshape(1, 3), np.asarray(r.feet, float).reshape(-1, 3)]
        terrain = self.doc.terrain
        if not terrain.is_flat:
            if self._terrain_points is None or self._terrain_points[0] is not terrain:
                self._terrain_points = (terrain, terrain_scene(terrain)[0])
            pts.append(self._terrain_points[1])
        plan = self.doc.plan
        if plan is not None:
            if self._plan_points is None or self._plan_points[0] is not plan:
                tr = plan.trajectory
                s = tr.samples(np.linspace(0.0, tr.duration, 4 * len(tr.t)))
                self._plan_points = (plan, np.vstack([tr.com_path(), s.p, s.feet.reshape(-1, 3)]))
            pts.append(self._plan_points[1])
        self.canvas3d.frame_points = np.vstack(pts)

    def preview_pose(self, which: str, pose: Pose) -> None:
        """A pose being typed (not yet in the document)."""
        self._preview[which] = pose
        self.show_preview()

    def preview_model(self, model: Model) -> None:
        """A model being typed (not yet in the document)."""
        self._preview_model = model
        self.canvas3d.set_model(model)
        self.show_preview()

    def show_preview(self) -> None:
        """The edited scenario: goal (ghost), start, and the plan's path."""
        self._update_frame_points()
        self.replaying = False
        self._t = None
        self.canvas3d.set_overlays((), None)
        model = self._preview_model or self.doc.model
        a, b = self._preview["initial"], self._preview["final"]
        robots = [RobotPose.standing(model, b.position, b.quat, ghost=True),
                  RobotPose.standing(model, a.position, a.quat)]
        plan = self.doc.plan
        path = plan.trajectory.com_path() if plan is not None else None
        self.canvas3d.set_robots(robots, path, path_current=self.doc.plan_current)

    def show_frame(self, t: float) -> None:
        """The plan at time ``t`` (s): drawn now (a replay frame)."""
        plan = self.doc.plan
        if plan is None:
            return
        self.replaying = True
        pos, quat, feet, contact = plan.trajectory.sample(t)
        cv = self.canvas3d
        # A plan for earlier edits (live mode plays it until the new one arrives): greyed.
        cv.robots = [RobotPose(tuple(pos), tuple(quat), tuple(map(tuple, feet)), tuple(bool(c) for c in contact),
                               ghost=not self.doc.plan_current)]
        cv.path = plan.trajectory.com_path()
        cv.path_current = self.doc.plan_current
        self._t = float(t)
        self._set_overlays(plan, t)
        if self.follow_var.get():
            cv.follow(pos)
        cv.cancel_pending()
        cv.draw()

    # Overlays --------------------------------------------------------------------------
    def fill_overlay_menu(self, menu: tk.Menu) -> None:
        """One checkbutton per overlay (the strip's menu; the View menu can hold the same)."""
        for name in OVERLAYS:
            menu.add_checkbutton(label=OVERLAY_LABELS[name], variable=self.overlay_vars[name],
                                 command=self.overlays_changed)

    @property
    def overlays_on(self) -> tuple[str, ...]:
        return tuple(n for n in OVERLAYS if self.overlay_vars[n].get())

    def set_overlay(self, name: str, on: bool) -> None:
        self.overlay_vars[name].set(bool(on))
        self.overlays_changed()

    def overlays_changed(self) -> None:
        """A toggle changed: the frame shown is drawn again with the overlays chosen."""
        on = self.overlays_on
        # The text stays (its width is counted on); a tint says some are on.
        self.overlay_button.configure(background="#b9d3ee" if on else "#dcdad5")
        if self.replaying and self._t is not None:
            self.show_frame(self._t)

    def _set_overlays(self, plan, t: float) -> None:
        cv = self.canvas3d
        on = self.overlays_on
        status = str(plan.result.get("status", "optimal"))
        mark = [] if status in ("optimal", "acceptable") else [f"DID NOT CONVERGE ({status})"]
        if not on:
            if cv.overlays or cv.legend != " · ".join(mark):
                cv.set_overlays((), None, legend=" · ".join(mark))
            return
        try:
            d = plan_validated(plan)
        except Exception:  # not a full result (no model, forces): nothing to draw over it
            cv.set_overlays((), None, legend=" · ".join(mark + ["overlays: this plan has no forces to show"]))
            return
        prev = self.doc.previous_plan
        ghost = None
        if "ghost" in on and prev is not None:
            try:
                ghost = plan_validated(prev)
            except Exception:
                ghost = None
        legend = mark  # the canvas adds the force arrows' scale: it follows the view's zoom
        if "ghost" in on and ghost is None:
            legend.append("ghost: no previous plan yet (it is the plan a new START replaces)")
        cv.set_overlays(on, overlay_state_at(d, t, ghost), float(d["model"]["friction"]), None,
                        " · ".join(legend))

    # Strip -----------------------------------------------------------------------------
    def fit_ranges(self, shrink: bool) -> None:
        """Axis ranges that hold the start and goal (the terrain's features, the plan's
        path); ``shrink``
        lets them get smaller (a scenario was opened), else they only grow."""
        pts = [np.array([self.doc.initial.position, self.doc.final.position])]
        terrain = self.doc.terrain
        if not terrain.is_flat:  # the features' footprints
            ends = terrain.edges().reshape(-1, 2)
            pts.append(np.column_stack([ends, np.zeros(len(ends))]))
        if self.doc.plan is not None:
            pts.append(self.doc.plan.trajectory.com_path())
        need = fitted_ranges(np.vstack(pts))
        if not shrink:
            need = tuple(max(c, n) for c, n in zip(self.canvas3d.ranges, need))
        for var, r in zip(self.range_vars, need):
            var.set(f"{r:g}")
        self.canvas3d.set_ranges(need)

    def ranges_changed(self) -> None:
        ranges, errors = [], []
        current = self.canvas3d.ranges
        for i, (axis, var) in enumerate(zip("XYZ", self.range_vars)):
            try:
                ranges.append(parse_number(f"{axis} range", var.get(), lo=AXIS_RANGE[0], hi=AXIS_RANGE[1]))
            except InputError as e:
                errors.append(str(e))
                var.set(f"{current[i]:g}")
                ranges.append(current[i])
        message = "; ".join(errors) + (" — kept the previous range" if errors else "")
        self.range_error.set(message)
        self.canvas3d.hover.configure(foreground=ERROR_COLOUR if message else "")
        self.canvas3d.set_hint(message or self.default_hint())
        self.canvas3d.set_ranges(ranges)

    def show_status(self, text: str, ms: int = STATUS_MS) -> None:
        """A message about what the window did (File › Export: "Wrote run.csv: …") in the
        line under the canvas, in view whatever tab the side panel shows, for ``ms``."""
        if self._status_job is not None:
            self.frame.after_cancel(self._status_job)
        self.canvas3d.hover.configure(foreground=INFO_COLOUR)
        self.canvas3d.set_hint(text)
        self._status_job = self.frame.after(ms, self._status_done)

    def _status_done(self) -> None:
        self._status_job = None
        message = self.range_error.get()
        try:
            self.canvas3d.hover.configure(foreground=ERROR_COLOUR if message else "")
            self.canvas3d.set_hint(message or self.default_hint())
        except tk.TclError:  # the window closed meanwhile
            pass

    @property
    def status(self) -> str:
        """The status message shown (or "")."""
        return self.canvas3d.hint if self._status_job is not None else ""

    def visibility_changed(self) -> None:
        self.canvas3d.set_visibility(axes=self.axes_var.get(), robot=self.robot_var.get(),
                                     points=self.points_var.get())

    def look_from(self, preset: str) -> None:
        self.canvas3d.look_from(preset)

    def fit(self) -> None:
        self.canvas3d.fit()
