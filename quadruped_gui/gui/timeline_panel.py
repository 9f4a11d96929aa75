"""The timeline panel: ``timeline.Timeline`` of the document's plan embedded with
``FigureCanvasTkAgg``, under a header row (title, what the plan is, the strips menu,
collapse).

* A replay frame moves only the cursor (``set_time(t)``: ``Timeline.set_cursor`` then
  ``blit``); full redraws happen on a new plan, a change of strips, a resize, and when
  the plan goes out of date or back.
* A click or a drag on the strips calls ``on_seek(t)`` (the replay goes there); the
  line under the figure gives the values under the pointer.
* A plan that is out of date (solved for earlier edits) is shown greyed, one that did
  not converge tinted red, and the header says which.
* The fidelity strip needs ``check``'s RK4 integration of every step (seconds on long
  plans): it is computed in a background thread and the strip appears when it is done.
"""

from __future__ import annotations

import logging
import tkinter as tk
from tkinter import ttk
from typing import Callable, Sequence

from matplotlib.backends.backend_tkagg import FigureCanvasTkAgg
from matplotlib.figure import Figure

from ..outputs.report import CONVERGED, NOT_CONVERGED_MARK
from ..outputs.timeline import STRIPS, Timeline
from .background import Background, fidelity_of, plan_check, plan_validated
from .document import Document
from ..srbd import LEGS
from .widgets import ERROR_COLOUR, STALE_COLOUR, Tooltip

log = logging.getLogger(__name__)

WINDOW_STRIPS = ("force", "friction")  # shown at first (the grid below shows the contacts); the menu adds more
MIN_VIEW = 330  # px the 3D view above keeps (strip rows, a 250 px canvas, its hover line)
MIN_FIGURE = 150  # px: below this the timeline opens collapsed (its header stays)
MAX_FIGURE = 300  # px the figure takes at first on a large screen
STALE_FACE = "#e6e6e6"
UNCONVERGED_FACE = "#fdecea"
EMPTY_TEXT = "The timeline of the plan shows here after START (or File › Open result…)."
HINT = "click or drag on the timeline to move the replay · hover for the values"


class TimelinePanel:
    """In ``self.frame``: the timeline of ``doc.plan``. ``on_seek(t)`` is called with
    the time (s) clicked or dragged to. ``set_time(t)`` moves the cursor (each replay
    frame), ``set_time(None)`` hides it."""

    def __init__(self, parent, doc: Document, on_seek: Callable[[float], None] = lambda t: None,
                 strips: Sequence[str] = WINDOW_STRIPS, width: int = 600, height: int = 190, dpi: float = 100.0):
        self.doc, self.on_seek = doc, on_seek
        self.frame = ttk.Frame(parent)
        self.timeline: Timeline | None = None
        self.full_draws = 0  # full figure draws so far (the benchmark and tests read it)
        self.blits = 0  # cursor blits so far
        self._plan = None
        self._current = None
        self._t: float | None = None
        self._dragging = False
        self._fidelity_pending = False
        self.bg = Background(self.frame)

        head = ttk.Frame(self.frame)
        head.pack(side="top", fill="x")
        self.collapse_button = ttk.Button(head, text="▾", width=2, style="Small.TButton", command=self.toggle)
        self.collapse_button.pack(side="left")
        Tooltip(self.collapse_button, "Hide / show the timeline")
        ttk.Label(head, text="Timeline", style="Head.TLabel").pack(side="left", padx=(2, 8))
        self.strip_vars = {name: tk.BooleanVar(value=name in strips) for name in STRIPS}
        self.strips_button = ttk.Menubutton(head, text="strips ▾")
        menu = tk.Menu(self.strips_button, tearoff=False)
        for name, label in STRIPS.items():
            menu.add_checkbutton(label=label, variable=self.strip_vars[name],
                                 command=lambda n=name: self._strip_toggled(n))
        self.strips_button["menu"] = self.strips_menu = menu
        self.strips_button.pack(side="right")
        Tooltip(self.strips_button, "Which strips to show")
        self.status_var = tk.StringVar(value="")
        self.status_label = ttk.Label(head, textvariable=self.status_var, foreground=STALE_COLOUR)
        self.status_label.pack(side="left", fill="x", expand=True)

        self.body = ttk.Frame(self.frame)
        self.body.pack(side="top", fill="both", expand=True)
        self.hover_var = tk.StringVar(value=HINT)
        self.hover = ttk.Label(self.body, textvariable=self.hover_var, foreground="#37474f", anchor="w")
        self.hover.pack(side="bottom", fill="x")
        self.figure = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasTkAgg(self.figure, master=self.body)
        self.widget = self.canvas.get_tk_widget()
        self.widget.configure(width=width, height=height, highlightthickness=0)
        self.widget.pack(side="top", fill="both", expand=True)
        self.canvas.mpl_connect("draw_event", self._counted)
        self.canvas.mpl_connect("button_press_event", self._press)
        self.canvas.mpl_connect("button_release_event", self._release)
        self.canvas.mpl_connect("motion_notify_event", self._motion)
        self.canvas.mpl_connect("figure_leave_event", lambda e: self.hover_var.set(HINT))
        self.collapsed = False
        self._sash_before: int | None = None
        self._split_done = False
        if isinstance(parent, ttk.Panedwindow):
            parent.bind("<Configure>", self._first_split, add="+")
        doc.subscribe(self._changed)
        self._plan = doc.plan
        self._current = doc.plan_current
        self._build()

    # State -----------------------------------------------------------------------------
    @property
    def strips(self) -> tuple[str, ...]:
        """The strips chosen in the menu (``timeline.STRIPS`` names, in that order)."""
        return tuple(n for n in STRIPS if self.strip_vars[n].get())

    @property
    def fidelity_ready(self) -> bool:
        return self.timeline is not None and self.timeline.data.fidelity is not None

    def _counted(self, event) -> None:
        self.full_draws += 1

    def _changed(self, changes) -> None:
        if not {"plan", "loaded"} & changes:
            return
        plan = self.doc.plan
        if plan is not self._plan:
            self._plan = plan
            self._current = self.doc.plan_current
            self._build()
        elif plan is not None and self.doc.plan_current != self._current:
            self._current = self.doc.plan_current
            self._redraw()

    def _build(self) -> None:
        """A new plan (or none): a new timeline on the same figure."""
        if self.timeline is not None:
            self.timeline.close()
            self.timeline = None
        self._fidelity_pending = False
        plan = self._plan
        if plan is None:
            self._empty(EMPTY_TEXT)
            return
        try:
            d = plan_validated(plan)
        except Exception as e:
            self._empty(f"No timeline for this plan: {e}")
            return
        report = plan.extra.get("check")
        fid = fidelity_of(report) if report is not None else False
        try:
            self.timeline = Timeline(d, self._drawable(self.strips, fid is not False), figure=self.figure,
                                     fidelity=fid)
        except Exception as e:  # a plan the figure cannot show must not break the window
            log.exception("timeline of the plan failed")
            self._empty(f"No timeline for this plan: {e}")
            return
        if fid is False:
            self._fidelity_pending = True
            self.bg.run(lambda p=plan: plan_check(p), lambda rep, p=plan: self._fidelity_done(p, rep),
                        lambda e, p=plan: self._fidelity_failed(p, e))
        self._redraw(rebuild=False)

    def _fidelity_done(self, plan, report) -> None:
        if plan is not self._plan or self.timeline is None:
            return
        self._fidelity_pending = False
        self.timeline.data.fidelity = fidelity_of(report)
        if "fidelity" in self.strips:
            self._redraw()
        else:
            self._update_status()

    def _fidelity_failed(self, plan, error) -> None:
        if plan is self._plan:
            self._fidelity_pending = False
            log.error("fidelity of the plan failed: %s", error)
            self._update_status(f"fidelity not available: {error}")

    def _drawable(self, strips, fidelity_known: bool) -> tuple[str, ...]:
        out = tuple(s for s in strips if s != "fidelity" or fidelity_known)
        return out or ("contact",)

    def _empty(self, text: str) -> None:
        fig = self.figure
        fig.clear()
        fig.set_layout_engine(None)
        fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=9, color="#607080", wrap=True)
        self._update_status()
        self.canvas.draw_idle()

    def _update_status(self, extra: str = "") -> None:
        plan = self._plan
        text, colour = "", STALE_COLOUR
        if plan is not None and self.timeline is not None:
            status = str(plan.result.get("status", "?"))
            parts = []
            if status not in CONVERGED:
                parts.append(f"{NOT_CONVERGED_MARK} ({status})")
                colour = ERROR_COLOUR
            if not self.doc.plan_current:
                parts.append("plan out of date: START to update it")
            if self._fidelity_pending and "fidelity" in self.strips:
                parts.append("computing the fidelity strip…")
            text = " · ".join(parts)
        if extra:
            text = f"{text} · {extra}" if text else extra
        self.status_var.set(text)
        self.status_label.configure(foreground=colour)

    def _redraw(self, rebuild: bool = True) -> None:
        """Full redraw: the strips again (after ``set_strips``), the out-of-date and
        not-converged tints, then one draw at idle time."""
        tl = self.timeline
        if tl is None:
            return
        if rebuild:
            tl.set_strips(self._drawable(self.strips, tl.data.fidelity is not None))
        status = str(self._plan.result.get("status", "?"))
        face = (STALE_FACE if not self.doc.plan_current else
                UNCONVERGED_FACE if status not in CONVERGED else "white")
        for ax in self.figure.axes:
            ax.set_facecolor(face)
        if self._t is not None:
            tl.set_cursor(self._t)
        self._update_status()
        if not self.collapsed:
            self.canvas.draw_idle()

    def set_strips(self, names: Sequence[str]) -> None:
        """Show these strips (``timeline.STRIPS`` names; at least one)."""
        names = set(names)
        if not names & set(STRIPS):
            raise ValueError(f"strips: choose at least one of {', '.join(STRIPS)}")
        for n, var in self.strip_vars.items():
            var.set(n in names)
        self._redraw()

    def _strip_toggled(self, name: str) -> None:
        if not self.strips:  # the last one cannot go
            self.strip_vars[name].set(True)
            return
        self._redraw()

    # Cursor ----------------------------------------------------------------------------
    def set_time(self, t: float | None) -> None:
        """Move the replay cursor to ``t`` s (None hides it): only the cursor is drawn."""
        self._t = None if t is None else float(t)
        tl = self.timeline
        if tl is None:
            return
        tl.set_cursor(self._t)
        if not self.collapsed and not tl.cursor_on_screen and self.widget.winfo_ismapped():
            tl.blit()
            self.blits += 1

    # Pointer ---------------------------------------------------------------------------
    def _time_of(self, event) -> float | None:
        if self.timeline is None or event.x is None:
            return None
        return self.timeline.time_at(event.x)  # matplotlib's x: figure pixels

    def _press(self, event) -> None:
        if event.button != 1:
            return
        t = self._time_of(event)
        if t is not None:
            self._dragging = True
            self.on_seek(t)

    def _release(self, event) -> None:
        self._dragging = False

    def _motion(self, event) -> None:
        t = self._time_of(event)
        if t is None:
            self.hover_var.set(HINT)
            return
        try:
            self.hover_var.set(self.readout(t))
        except Exception as e:  # a readout must never break the pointer
            self.hover_var.set(f"(no values: {e})")
        if self._dragging:
            self.on_seek(t)

    def readout(self, t: float) -> str:
        """One line: the values at ``t`` of the strips shown (``Timeline.values_at``)."""
        v = self.timeline.values_at(t)
        shown = self.timeline.strips
        parts = [f"t {v['t']:.3f} s (step {v['step']})"]
        if "contact" in shown:
            parts.append("contact " + " ".join(leg for leg in LEGS if v["contact"][leg]) or "none")
        if "force" in shown:
            parts.append("f_z " + " ".join(f"{leg} {v['normal_force_N'][leg]:.0f}" for leg in LEGS) + " N")
        if "friction" in shown:
            use = [f"{leg} {v['friction_use'][leg]:.2f}" for leg in LEGS if v["friction_use"][leg] is not None]
            parts.append("friction " + (" ".join(use) if use else "(no foot in contact)"))
        if "height" in shown:
            parts.append(f"height {v['height_m']:.3f} m")
        if "angles" in shown:
            parts.append(f"roll {v['roll_deg']:.1f}° pitch {v['pitch_deg']:.1f}° yaw {v['yaw_deg']:.1f}°")
        if "speed" in shown:
            parts.append(f"speed {v['speed_m_s']:.2f} m/s")
        if "fidelity" in shown and "position_defect_m" in v:
            parts.append(f"defect {v['position_defect_m'] * 1000:.3g} mm {v['rotation_defect_deg']:.3g}°")
        return " · ".join(parts)

    def hover_text(self) -> str:
        return self.hover_var.get()

    # Collapse --------------------------------------------------------------------------
    def toggle(self) -> None:
        self.set_collapsed(not self.collapsed)

    def _pane(self):
        """(paned window, index of the sash above this pane) when in one, else None."""
        pw = self.frame.master
        if not isinstance(pw, ttk.Panedwindow):
            return None
        panes = [str(p) for p in pw.panes()]
        i = panes.index(str(self.frame)) if str(self.frame) in panes else -1
        return (pw, i - 1) if i >= 1 else None

    def _first_split(self, event) -> None:
        """Once the paned window has its height: the timeline takes what the 3D view can
        spare (up to ``MAX_FIGURE``), or opens collapsed on a small screen."""
        if self._split_done or event.height < 100:
            return
        pane = self._pane()
        if pane is None:
            return
        self._split_done = True
        pw, sash = pane
        head = self.collapse_button.winfo_reqheight() + 4
        extra = head + self.hover.winfo_reqheight()
        figure = min(MAX_FIGURE, event.height - MIN_VIEW - extra)
        if figure < MIN_FIGURE:
            self._sash_before = max(MIN_VIEW, event.height - extra - MIN_FIGURE)
            self.set_collapsed(True)
        else:
            pw.sashpos(sash, event.height - extra - figure)

    def set_collapsed(self, collapsed: bool) -> None:
        """Hide the figure (only the header row stays; the 3D view takes the room) or
        show it again at the size it had."""
        if collapsed == self.collapsed:
            return
        self.collapsed = collapsed
        pane = self._pane()
        if collapsed:
            self.body.pack_forget()
            self.collapse_button.configure(text="▸")
            if pane is not None:
                pw, sash = pane
                if self._sash_before is None:
                    self._sash_before = pw.sashpos(sash)
                pw.pane(self.frame, weight=0)
                pw.update_idletasks()
                pw.sashpos(sash, pw.winfo_height() - self.collapse_button.winfo_reqheight() - 6)
        else:
            self.body.pack(side="top", fill="both", expand=True)
            self.collapse_button.configure(text="▾")
            if pane is not None:
                pw, sash = pane
                pw.pane(self.frame, weight=1)
                if self._sash_before is not None:
                    pw.sashpos(sash, self._sash_before)
            self._sash_before = None
            self.canvas.draw_idle()

    def close(self) -> None:
        self.bg.close()
