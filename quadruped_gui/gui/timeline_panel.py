"""The timeline panel: ``timeline.Timeline`` of the document's plan embedded with
``FigureCanvasTkAgg``, under a header row (what the plan is, the strips menu); the
figure scrolls when its strips, each at least ``MIN_STRIP`` px, do not fit.

* A replay frame moves only the cursor (``set_time(t)``: ``Timeline.set_cursor`` then
  ``blit``); full redraws happen on a new plan, a change of strips, a resize, and when
  the plan goes out of date or back.
* A click or a drag on the strips calls ``on_seek(t)`` (the replay goes there); the
  line under the figure gives the values under the pointer.
* A plan that is out of date (solved for earlier edits) is shown greyed, one that did
  not converge tinted red, and the header says which.
* The torque strip (``timeline.LEGS_STRIPS``) is for a robot with legs: its menu entry is
  greyed, and the strip left out, for a plan of a model without legs.
* The fidelity strip needs ``check``'s RK4 integration of every step (seconds on long
  plans): it is computed in a background thread and the strip appears when it is done.
* matplotlib is not needed for the window's first frame: the figure is made when the
  panel is first shown or a plan arrives (``figure``), and ``preload_matplotlib``
  imports it in a thread meanwhile, once the window is up.
"""

from __future__ import annotations

import logging
import tkinter as tk
from tkinter import ttk
import threading
from typing import Callable, Sequence

from ..outputs.report import CONVERGED, NOT_CONVERGED_MARK
from ..outputs.timeline import LEGS_STRIPS, STRIPS, Timeline, figure_height_for, torque_words
from .background import Background, fidelity_of, plan_check, plan_validated
from .document import Document
from ..srbd import LEGS
from .widgets import ERROR_COLOUR, STALE_COLOUR, Tooltip

log = logging.getLogger(__name__)

WINDOW_STRIPS = ("force", "friction")  # shown at first (the grid below shows the contacts); the menu adds more
MIN_STRIP = 60  # px of plot height each strip keeps at least: the strips scroll rather than shrink
STALE_FACE = "#e6e6e6"
UNCONVERGED_FACE = "#fdecea"
EMPTY_TEXT = "The timeline of the plan shows here after START (or File › Open result…)."
HINT = "click or drag on the timeline to move the replay · hover for the values"


def preload_matplotlib() -> threading.Thread:
    """Import matplotlib's figure and Agg renderer in a daemon thread (about half of
    the window's import time), so that the timeline's first show does not wait for it.
    The Tk backend itself is imported on the main thread when the figure is made."""
    def load():
        try:
            import matplotlib.backends.backend_agg  # noqa: F401
            import matplotlib.figure  # noqa: F401
        except Exception:  # the figure's own import reports it, where it is needed
            log.debug("preloading matplotlib failed", exc_info=True)

    t = threading.Thread(target=load, name="preload-matplotlib", daemon=True)
    t.start()
    return t


class TimelinePanel:
    """In ``self.frame``: the timeline of ``doc.plan``. ``on_seek(t)`` is called with
    the time (s) clicked or dragged to. ``set_time(t)`` moves the cursor (each replay
    frame), ``set_time(None)`` hides it."""

    def __init__(self, parent, doc: Document, on_seek: Callable[[float], None] = lambda t: None,
                 strips: Sequence[str] = WINDOW_STRIPS, width: int = 600, height: int = 190, dpi: float = 100.0):
        self.doc, self.on_seek = doc, on_seek
        self.frame = ttk.Frame(parent)
        self._timeline: Timeline | None = None
        self.full_draws = 0  # full figure draws so far (the benchmark and tests read it)
        self.blits = 0  # cursor blits so far
        self._plan = None
        self._current = None
        self._t: float | None = None
        self._dragging = False
        self._fidelity_pending = False
        self._pending: str | None = None  # "build" or "redraw" waiting (_later)
        self._pending_job = None
        self.bg = Background(self.frame)

        head = ttk.Frame(self.frame)
        head.pack(side="top", fill="x")
        self.head = head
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
        # The figure sits in a scrolled canvas: as tall as the room given, but never so
        # short that a strip gets less than MIN_STRIP px; then the strips scroll.
        self.scroller = tk.Canvas(self.body, highlightthickness=0, borderwidth=0, width=width, height=height)
        self.vbar = ttk.Scrollbar(self.body, orient="vertical", command=self.scroller.yview)
        self.scroller.configure(yscrollcommand=self.vbar.set)
        self.scroller.pack(side="left", fill="both", expand=True)
        self._size = (width, height, dpi)
        self._figure = self._canvas = self._widget = None  # made by _make_figure
        self.scroller.bind("<Configure>", lambda e: self._fit())
        self.frame.bind("<Map>", self._mapped, add="+")  # first shown: the figure
        doc.subscribe(self._changed)
        self._plan = doc.plan
        self._current = doc.plan_current
        if self._plan is not None:
            self._build()

    @property
    def timeline(self) -> Timeline | None:
        """The plan's ``Timeline`` (built now if it waits for the panel to be shown)."""
        if self._pending == "build":
            self.flush()
        return self._timeline

    # The figure (made on first use) -----------------------------------------------------
    @property
    def figure(self):
        """The matplotlib ``Figure`` (made, with its Tk canvas, on first use; what waits
        for the panel to be shown is drawn on it first)."""
        if self._figure is None:
            self._make_figure()
        if self._pending is not None:
            self.flush()
        return self._figure

    @property
    def canvas(self):
        """The ``FigureCanvasTkAgg`` holding ``figure``."""
        self.figure
        return self._canvas

    @property
    def widget(self):
        """The Tk widget of ``canvas``."""
        self.figure
        return self._widget

    def _mapped(self, event=None) -> None:
        if self._figure is None:
            self._make_figure()
        if self._pending is not None and self._pending_job is None:
            self._do_pending()

    def _make_figure(self) -> None:
        from matplotlib.backends.backend_tkagg import FigureCanvasTkAgg
        from matplotlib.figure import Figure

        width, height, dpi = self._size
        self._figure = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self._canvas = FigureCanvasTkAgg(self._figure, master=self.scroller)
        self._widget = self._canvas.get_tk_widget()
        self._widget.configure(width=width, height=height, highlightthickness=0)
        self._window = self.scroller.create_window(0, 0, window=self._widget, anchor="nw")
        for seq, step in (("<Button-4>", -1), ("<Button-5>", 1)):
            self._widget.bind(seq, lambda e, s=step: self._scroll(s), add="+")
        self._widget.bind("<MouseWheel>", lambda e: self._scroll(-1 if e.delta > 0 else 1), add="+")
        self._canvas.mpl_connect("draw_event", self._counted)
        self._canvas.mpl_connect("button_press_event", self._press)
        self._canvas.mpl_connect("button_release_event", self._release)
        self._canvas.mpl_connect("motion_notify_event", self._motion)
        self._canvas.mpl_connect("figure_leave_event", lambda e: self.hover_var.set(HINT))
        if self._plan is None:
            self._empty(EMPTY_TEXT)
        self._fit()

    # State -----------------------------------------------------------------------------
    @property
    def strips(self) -> tuple[str, ...]:
        """The strips chosen in the menu (``timeline.STRIPS`` names, in that order)."""
        return tuple(n for n in STRIPS if self.strip_vars[n].get())

    @property
    def fidelity_ready(self) -> bool:
        tl = self.timeline
        return tl is not None and tl.data.fidelity is not None

    def _counted(self, event) -> None:
        self.full_draws += 1

    def _changed(self, changes) -> None:
        if not {"plan", "loaded"} & changes:
            return
        plan = self.doc.plan
        if plan is not self._plan:
            self._plan = plan
            self._current = self.doc.plan_current
            self._later("build")
        elif plan is not None and self.doc.plan_current != self._current:
            self._current = self.doc.plan_current
            self._later("redraw")

    def _later(self, what: str) -> None:
        """A build (new plan) or a redraw (its tint): hidden, when the panel is next
        shown; shown, once Tk has drawn the 3D view's frame (the figure takes far longer
        to draw: a live edit's new plan is on screen first)."""
        if self._pending != "build":
            self._pending = what
        if self._figure is None or not self.frame.winfo_ismapped():
            if self._timeline is not None and what == "build":
                self._timeline.close()  # no longer the plan's: nothing may read it
                self._timeline = None
            return
        if self._pending_job is None:
            self._pending_job = self.frame.after_idle(
                lambda: setattr(self, "_pending_job", self.frame.after(0, self._do_pending)))

    def _do_pending(self) -> None:
        self._pending_job = None
        what, self._pending = self._pending, None
        if what == "build":
            self._build()
        elif what == "redraw":
            self._redraw()

    def flush(self) -> None:
        """Build or redraw now what waits (tests and exports read the figure)."""
        if self._pending_job is not None:
            try:
                self.frame.after_cancel(self._pending_job)
            except tk.TclError:
                pass
            self._pending_job = None
        if self._pending is not None:
            if self._figure is None:
                self._make_figure()
            self._do_pending()

    def _build(self) -> None:
        """A new plan (or none): a new timeline on the same figure."""
        if self._timeline is not None:
            self._timeline.close()
            self._timeline = None
        self._fidelity_pending = False
        plan = self._plan
        if plan is None:
            if self._figure is None:  # made when first shown, with this text
                self._update_status()
            else:
                self._empty(EMPTY_TEXT)
            return
        try:
            d = plan_validated(plan)
        except Exception as e:
            self._empty(f"No timeline for this plan: {e}")
            return
        report = plan.extra.get("check")
        fid = fidelity_of(report) if report is not None else False
        legs = isinstance(d.get("model"), dict) and isinstance(d["model"].get("legs"), dict)
        self._legs_strips_state(legs)
        try:
            self._timeline = Timeline(d, self._drawable(self.strips, fid is not False, legs), figure=self.figure,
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
        if plan is not self._plan or self._timeline is None:
            return
        self._fidelity_pending = False
        self._timeline.data.fidelity = fidelity_of(report)
        if "fidelity" in self.strips:
            self._redraw()
        else:
            self._update_status()

    def _fidelity_failed(self, plan, error) -> None:
        if plan is self._plan:
            self._fidelity_pending = False
            log.error("fidelity of the plan failed: %s", error)
            self._update_status(f"fidelity not available: {error}")

    def _drawable(self, strips, fidelity_known: bool, legs: bool = True) -> tuple[str, ...]:
        out = tuple(s for s in strips if (s != "fidelity" or fidelity_known) and (legs or s not in LEGS_STRIPS))
        return out or ("contact",)

    def _legs_strips_state(self, legs: bool) -> None:
        """The menu entries of the strips of a robot with legs: usable only for such a plan."""
        for i, name in enumerate(STRIPS):
            if name in LEGS_STRIPS:
                self.strips_menu.entryconfigure(i, state="normal" if legs else "disabled")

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
        if plan is not None and self._timeline is not None:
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
        tl = self._timeline
        if tl is None:
            return
        if rebuild:
            tl.set_strips(self._drawable(self.strips, tl.data.fidelity is not None, tl.data.has_legs))
        self._fit()
        status = str(self._plan.result.get("status", "?"))
        face = (STALE_FACE if not self.doc.plan_current else
                UNCONVERGED_FACE if status not in CONVERGED else "white")
        for ax in self.figure.axes:
            ax.set_facecolor(face)
        if self._t is not None:
            tl.set_cursor(self._t)
        self._update_status()
        self.canvas.draw_idle()

    # Size ------------------------------------------------------------------------------
    def needed_height(self) -> int:
        """The figure height (px) at which every strip drawn has ``MIN_STRIP`` px."""
        strips = self._timeline.strips if self._timeline is not None else ()
        return figure_height_for(strips, MIN_STRIP, self._size[2]) if strips else 0

    def _fit(self) -> None:
        """The figure fills the room given, or is as tall as its strips need and scrolls."""
        sc = self.scroller
        w, h = sc.winfo_width(), sc.winfo_height()
        if w < 20 or self._figure is None:
            return  # not laid out or not made yet: its first <Configure> or _make_figure fits it
        need = self.needed_height()
        scrolls = need > h
        if scrolls and not self.vbar.winfo_ismapped():
            self.vbar.pack(side="right", fill="y", before=sc)
        elif not scrolls and self.vbar.winfo_ismapped():
            self.vbar.pack_forget()
        fig_h = max(h, need)
        sc.itemconfigure(self._window, width=w, height=fig_h)
        sc.configure(scrollregion=(0, 0, w, fig_h))
        if not scrolls:
            sc.yview_moveto(0.0)

    @property
    def scrolls(self) -> bool:
        return self.vbar.winfo_ismapped()

    def _scroll(self, step: int) -> str | None:
        if not self.scrolls:
            return None
        self.scroller.yview_scroll(step * 3, "units")
        return "break"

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
        tl = self._timeline
        if tl is None:
            return
        tl.set_cursor(self._t)
        if not tl.cursor_on_screen and self._widget.winfo_ismapped():
            tl.blit()
            self.blits += 1

    # Pointer ---------------------------------------------------------------------------
    def _time_of(self, event) -> float | None:
        if self._timeline is None or event.x is None:
            return None
        return self._timeline.time_at(event.x)  # matplotlib's x: figure pixels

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
        v = self._timeline.values_at(t)
        shown = self._timeline.strips
        parts = [f"t {v['t']:.3f} s (step {v['step']})"]
        if "contact" in shown:
            parts.append("contact " + " ".join(leg for leg in LEGS if v["contact"][leg]) or "none")
        if "force" in shown:
            parts.append("f_z " + " ".join(f"{leg} {v['normal_force_N'][leg]:.0f}" for leg in LEGS) + " N")
        if "friction" in shown:
            use = [f"{leg} {v['friction_use'][leg]:.2f}" for leg in LEGS if v["friction_use"][leg] is not None]
            parts.append("friction " + (" ".join(use) if use else "(no foot in contact)"))
        if "height" in shown:
            over = f" ({v['height_m'] - v['ground_m']:.3f} over the ground)" if v.get("ground_m") is not None else ""
            parts.append(f"height {v['height_m']:.3f} m{over}")
        if "angles" in shown:
            parts.append(f"roll {v['roll_deg']:.1f}° pitch {v['pitch_deg']:.1f}° yaw {v['yaw_deg']:.1f}°")
        if "speed" in shown:
            parts.append(f"speed {v['speed_m_s']:.2f} m/s")
        if "torque" in shown and "torque_use" in v:
            parts.append(torque_words(v))
        if "fidelity" in shown and "position_defect_m" in v:
            parts.append(f"defect {v['position_defect_m'] * 1000:.3g} mm {v['rotation_defect_deg']:.3g}°")
        return " · ".join(parts)

    def hover_text(self) -> str:
        return self.hover_var.get()

    def chrome_height(self) -> int:
        """The panel's height other than the figure: the header row and the hover line."""
        return self.head.winfo_reqheight() + self.hover.winfo_reqheight() + 4

    def close(self) -> None:
        self.bg.close()
