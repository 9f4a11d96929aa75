"""The shell: the window's menus, keys and layout, and the wiring of the panels to the
document. The panels know the document and plain callbacks, never the shell.

Layout (a new panel is one file plus a few lines in ``_build``)::

    ┌ menus: File Edit Solve Replay View Help ─────────────────────────────────┐
    │ view column (PanedWindow, vertical)      │ side panel (scrolls)          │
    │   3D view: strip + canvas                │   solve panel                 │
    │   timeline (collapsible pane)            │   notebook: Motion │ Robot │…  │
    │                                          │   solve report                │
    │ replay bar (always visible)              │                               │
    ├──────────────────────────────────────────┴───────────────────────────────┤
    │ (packed first, at the bottom: always its full height)                     │
    │ gait grid (ruler, cells, controls)                                        │
    └───────────────────────────────────────────────────────────────────────────┘
"""

from __future__ import annotations

import argparse
import logging
import logging.handlers
import os
import signal
import sys
import time
import tkinter as tk
import traceback
from pathlib import Path
from tkinter import filedialog, messagebox, ttk

from . import __version__
from .gui.logic import AppState, controls_for
from .gui.arguments import gui_arguments
from .errors import InputError
from .files.results import file_dict, load_result
from .files.scenario import Scenario, load_scenario, save_scenario, write_json_atomic
from .gui.worker import make_solver
from .gui.background import abandon_checker, warm_up_checker
from .gui.document import Document
from .gui.export_menu import ExportActions
from .gui.keys import WindowKeys, bind_select_all
from .gui.failure_mark import FailureMark
from .gui.foothold_marks import FootholdMarks
from .gait_grid import GridPanel
from .gui.model_form import ModelForm
from .gui.motion_form import MotionForm
from .gui.reach_marks import ReachMarks
from .gui.recent import RecentFiles
from .gui.recovery import RecoveryFile, left_over, state_dir
from .gui.replay_bar import ReplayBar
from .gui.report_panel import ReportPanel
from .gui.solve_panel import SolvePanel
from .gui.suggest_gaits import SuggestDialog
from .gui.terrain_form import TerrainForm
from .gui.timeline_panel import TimelinePanel, preload_matplotlib
from .gui.view_panel import ViewPanel
from .gui.widgets import ScrollFrame
from .gui.layout import SIDE_WIDTH, Layout
from .outputs.report import CONVERGED

log = logging.getLogger(__name__)

SCENARIO_FILETYPES = [("Scenario files", "*.json"), ("All files", "*")]
ROBOT_FILETYPES = [("Robot files", "*.json"), ("All files", "*")]
ROBOT_SOURCE_FILETYPES = [("URDF or MJCF files", "*.urdf *.xml"), ("All files", "*")]
RESULT_FILETYPES = [("Result files", "*.result.json"), ("JSON files", "*.json"), ("All files", "*")]
TICK_MS = 250  # lets Python run signal handlers (SIGTERM) while Tk waits for events
RECOVERY_DELAY = 1.0  # s from an edit to its recovery file (the tick writes it)
END_SIGNALS = ("SIGTERM", "SIGHUP", "SIGINT")  # write the recovery file and end at once
MIN_SIZE = (1024, 612)  # the window's inside; with the menu bar about 1024 × 640

KEYS = (  # what Help › Keys lists: each entry's keys are bound in App._bind_keys
    ("F5", "START: solve the scenario as it stands"),
    ("Esc", "Cancel the solve"),
    ("Space", "play / pause the replay (a button reached with Tab: press it)"),
    ("← / →", "one step of the plan back / forward"),
    ("Home / End", "the plan's start / end"),
    ("Ctrl+Z", "undo the last edit"),
    ("Ctrl+Shift+Z, Ctrl+Y", "redo"),
    ("Ctrl+N / Ctrl+O", "new scenario / open a scenario"),
    ("Ctrl+Shift+N", "a new window, on a new scenario"),
    ("Ctrl+S / Ctrl+Shift+S", "save / save as"),
    ("Ctrl+R", "save the result"),
    ("Ctrl+W", "close this window (the last one: quit)"),
    ("Ctrl+Q", "quit: close every window"),
    ("F11 / F12", "the 3D view / the plan view (grid, timeline) takes the whole window, and back"),
    ("F1", "this list"),
)
FIELD_KEYS = (  # what the fields and Tab do (Tk's own bindings and keys.bind_select_all)
    ("Return", "in a field: apply the value typed"),
    ("Ctrl+A", "in a field: select all (typing then replaces it)"),
    ("Tab / Shift+Tab", "move the keyboard focus to the next / previous control"),
)
MOUSE = (
    ("3D view: left drag", "rotate about the world z axis and the screen's horizontal"),
    ("3D view: right drag", "pan"),
    ("3D view: wheel", "zoom about the pointer"),
    ("3D view: double right-click", "reset the view"),
    ("3D view: hover a point", "its world coordinates"),
    ("3D view: drag the goal marker, or Shift+left drag", "move the goal on the ground (live mode re-solves)"),
    ("grid: left click", "toggle a cell"),
    ("grid: right drag", "paint contact (or swing) on every cell crossed"),
    ("grid: middle click", "switch painting between contact and swing"),
    ("grid: click on the ruler", "move the replay to that time"),
    ("grid: wheel / Ctrl+wheel", "scroll / zoom the grid"),
    ("timeline: click or drag", "move the replay to that time"),
    ("timeline: hover", "the values under the pointer"),
)


class Windows:
    """The process's windows: the first on the ``tk.Tk`` root, each other on a
    ``tk.Toplevel`` of it (File › New window). Each has its own document, undo, solver and
    recovery file; the Tk root lives as long as one of them does (hidden once its own
    window closed), so that ``mainloop`` returns when the last one closes."""

    def __init__(self, tk_root: tk.Tk, worker_kind: str = "process"):
        self.tk_root = tk_root
        self.worker_kind = worker_kind
        self.new_worker = lambda: make_solver(self.worker_kind)  # a new window's solver (tests replace it)
        self.apps: list[App] = []
        tk_root.report_callback_exception = self._callback_failed

    @property
    def open(self) -> list[App]:
        """The windows not closed yet, oldest first."""
        return [a for a in self.apps if not a._closing]

    def _callback_failed(self, exc, value, tb) -> None:
        """An exception in a Tk callback: shown by the window that has the focus (else the
        newest open one)."""
        live = self.open
        if not live:
            log.error("unexpected error after the windows closed\n%s",
                      "".join(traceback.format_exception(exc, value, tb)))
            return
        focus = None
        try:
            w = self.tk_root.focus_get()
            focus = w.winfo_toplevel() if w is not None else None
        except (tk.TclError, KeyError):
            pass
        owner = next((a for a in live if a.root is focus), live[-1])
        owner._callback_failed(exc, value, tb)


class App:
    """One application window on a ``tk.Tk`` root (the first) or a ``tk.Toplevel`` of it
    (``new_window``), editing a ``Document``."""

    def __init__(self, root: tk.Misc, scenario: Scenario | None = None, path: str | None = None,
                 worker_kind: str = "process", worker=None, recent: RecentFiles | None = None,
                 windows: Windows | None = None):
        self.root = root
        self.windows = windows if windows is not None else Windows(root, worker_kind)
        self.windows.apps.append(self)
        self.doc = Document(scenario, path)
        self.worker = worker if worker is not None else make_solver(worker_kind)
        self.recent = recent if recent is not None else RecentFiles()
        self._closing = False
        self.suggest_search = None  # Tools › Suggest gaits: gait_search.suggest (tests replace it)
        self.suggest_dialog: SuggestDialog | None = None
        self._jobs: dict[str, str | None] = {}
        self.recovery = RecoveryFile()  # the unsaved edits, where a kill cannot lose them
        self._recovery_due: float | None = None
        # Dialogs (tests replace these).
        self.ask_open_path = lambda title, filetypes: filedialog.askopenfilename(
            parent=root, title=title, filetypes=filetypes)
        self.ask_save_path = lambda title, initial, filetypes: filedialog.asksaveasfilename(
            parent=root, title=title, filetypes=filetypes, defaultextension=".json", initialfile=initial)
        self.ask_robot_path = lambda initial, folder: filedialog.asksaveasfilename(
            parent=root, title="Write the robot file", filetypes=SCENARIO_FILETYPES[:1], defaultextension=".json",
            initialfile=initial, initialdir=folder)
        self.ask_yes_no_cancel = lambda title, text: messagebox.askyesnocancel(title, text, parent=root)
        self.ask_yes_no = lambda title, text: messagebox.askyesno(title, text, parent=root)
        self.show_error = lambda title, text: messagebox.showerror(title, text, parent=root)

        root.title("quadruped-gui")
        sw, sh = root.winfo_screenwidth(), root.winfo_screenheight()
        root.minsize(min(MIN_SIZE[0], sw), min(MIN_SIZE[1], sh - 40))
        self._style()
        self._build()
        self._build_menus()
        self._bind_keys()
        root.protocol("WM_DELETE_WINDOW", self.close_window)
        self.doc.subscribe(self._doc_changed)
        self._doc_changed(frozenset({"file", "history", "plan"}))
        self._jobs["warm"] = root.after(400, self._warm_up)
        self._jobs["tick"] = root.after(TICK_MS, self._tick)

    # Layout ----------------------------------------------------------------------------
    def _style(self) -> None:
        style = ttk.Style(self.root)
        if "clam" in style.theme_names():
            style.theme_use("clam")
        style.configure("Head.TLabel", font=("TkDefaultFont", 10, "bold"))
        style.configure("Start.TButton", font=("TkDefaultFont", 10, "bold"), padding=(10, 2))
        style.configure("TButton", padding=(6, 1))
        style.configure("Small.TButton", padding=(4, 0))
        style.map("TEntry", fieldbackground=[("invalid", "#ffe0e0")])

    def _build(self) -> None:
        root, doc = self.root, self.doc
        self.upper = ttk.PanedWindow(root, orient="horizontal")
        self.upper.pack(side="top", fill="both", expand=True)

        left = ttk.Frame(self.upper, padding=(4, 4, 2, 0))
        self.upper.add(left, weight=1)
        # The replay bar is packed first, at the bottom, so it never gets squeezed out.
        self.view_column = ttk.PanedWindow(left, orient="vertical")
        self.view = ViewPanel(self.view_column, doc, width=600, height=300)
        self.replay_bar = ReplayBar(left, doc, draw_frame=self._draw_frame, on_stop=self._replay_stopped,
                                    play_stale=lambda: self.solve_panel.live.on)
        self.replay_bar.frame.pack(side="bottom", fill="x", pady=(2, 2))
        self.view_column.pack(side="top", fill="both", expand=True)
        self.view_column.add(self.view.frame, weight=1)
        # Under the 3D view, one of: the gait grid (the plan's input) or the timeline (its output).
        self.lower = ttk.Notebook(self.view_column)
        self.view_column.add(self.lower, weight=0)
        grid_frame = ttk.Frame(self.lower, padding=(6, 2, 6, 2))
        self.timeline_panel = TimelinePanel(self.lower, doc, on_seek=self._seek)
        self.lower.add(grid_frame, text="Gait grid")
        self.lower.add(self.timeline_panel.frame, text="Timeline")

        # The side panel: START and the solve's progress always in view, then one tab each.
        side = self.side_frame = ttk.Frame(self.upper, width=SIDE_WIDTH)
        self.upper.add(side, weight=0)
        self.side = ttk.Notebook(side)
        tabs = {name: ScrollFrame(self.side, width=SIDE_WIDTH - 20) for name in ("Motion", "Robot", "Terrain",
                                                                                "Solver")}
        self.solve_panel = SolvePanel(side, doc, self.worker, commit_all=self.commit_all,
                                      on_state=self._update_controls, settings_parent=tabs["Solver"].inner,
                                      refused=self.refused_fields)
        self.solve_panel.frame.pack(side="top", fill="x")
        self.solve_panel.live.var.trace_add("write", lambda *_: self.replay_bar.refresh())
        self.side.pack(side="top", fill="both", expand=True)
        self.motion_form = MotionForm(tabs["Motion"].inner, doc, on_preview=self.view.preview_pose)
        self.motion_form.frame.pack(fill="x")
        self.model_form = ModelForm(tabs["Robot"].inner, doc, on_preview=self.view.preview_model,
                                    ask_file=lambda: self.ask_open_path("Robot file", ROBOT_FILETYPES))
        self.model_form.frame.pack(fill="x")
        self.terrain_form = TerrainForm(tabs["Terrain"].inner, doc)
        self.terrain_form.frame.pack(fill="x")
        self.view.terrain_drag.on_select = self.terrain_form.select  # a feature grabbed in the view: its fields
        self.report_panel = ReportPanel(self.side, doc, title=None)
        for name in ("Motion", "Robot", "Terrain", "Solver"):
            self.side.add(tabs[name].frame, text=name)
        self.side.add(self.report_panel.frame, text="Report")
        self.side_tabs = {name: tabs[name].frame for name in tabs} | {"Report": self.report_panel.frame}
        self.side_scrolls = tabs
        self.notebook = self.side  # the tabs that hold the forms (tests select them)
        self.exports = ExportActions(root, doc, show_error=lambda t, x: self.show_error(t, x),
                                     show_info=lambda text: self.view.show_status(text),
                                     overlays=lambda: self.view.overlays_on, cursor_time=self._replay_time)

        self.grid_panel = GridPanel(grid_frame, doc, on_seek=self._seek)
        self.grid_panel.frame.pack(fill="both", expand=True)
        self.reach_marks = ReachMarks(doc, self.motion_form)  # reach problems at the pose fields
        self.failure_mark = FailureMark(doc, self.grid_panel)  # where a failed solve failed
        self.solve_panel.result_listeners.append(self.failure_mark.on_result)
        self.foothold_marks = FootholdMarks(doc, self.grid_panel)  # the terrain features the plan stands on
        self.solve_panel.result_listeners.append(self._solve_ended)
        self.layout = Layout(self)
        self.whole: str | None = None  # a view in the whole window ("3d", "plan") or None
        self.whole_var = tk.StringVar(value="all")
        self.view_column.bind("<Configure>", self.layout.first_split, add="+")

    def _solve_ended(self, result: dict) -> None:
        """A solve that did not converge: its report (with "view it anyway") comes into view."""
        if str(result.get("status", "")) not in CONVERGED:
            self.side.select(self.report_panel.frame)

    def _build_menus(self) -> None:
        bar = tk.Menu(self.root)
        m = self.file_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="New", accelerator="Ctrl+N", command=self.new_scenario)
        m.add_command(label="New window", accelerator="Ctrl+Shift+N", command=self.new_window)
        m.add_command(label="Open scenario…", accelerator="Ctrl+O", command=self.open_dialog)
        self.recent_menu = tk.Menu(m, tearoff=False, postcommand=self._fill_recent)
        m.add_cascade(label="Open recent", menu=self.recent_menu)
        m.add_command(label="Save scenario", accelerator="Ctrl+S", command=self.save)
        m.add_command(label="Save scenario as…", accelerator="Ctrl+Shift+S", command=self.save_as)
        m.add_separator()
        m.add_command(label="Import robot…", command=self.import_robot_dialog)
        m.add_command(label="Open result…", command=self.open_result_dialog)
        m.add_command(label="Save result…", accelerator="Ctrl+R", command=self.save_result_dialog)
        m.add_separator()
        self.exports.add_to_menu(m)  # Export CSV…, Save timeline plot…, Export GIF…
        m.add_separator()
        m.add_command(label="Close window", accelerator="Ctrl+W", command=self.close_window)
        m.add_command(label="Quit", accelerator="Ctrl+Q", command=self.quit)
        bar.add_cascade(label="File", menu=m)

        m = self.edit_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="Undo", accelerator="Ctrl+Z", command=self.undo)
        m.add_command(label="Redo", accelerator="Ctrl+Shift+Z", command=self.redo)
        bar.add_cascade(label="Edit", menu=m)

        m = self.solve_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="START", accelerator="F5", command=self.start_solve)
        m.add_command(label="Cancel", accelerator="Esc", command=self.cancel_solve)
        bar.add_cascade(label="Solve", menu=m)

        rb = self.replay_bar
        m = self.replay_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="Play / pause", accelerator="Space", command=rb.toggle)
        m.add_command(label="Step back", accelerator="←", command=lambda: rb.step(-1))
        m.add_command(label="Step forward", accelerator="→", command=lambda: rb.step(1))
        m.add_command(label="To the start", accelerator="Home", command=rb.home)
        m.add_command(label="To the end", accelerator="End", command=rb.end)
        m.add_checkbutton(label="Loop", variable=rb.loop_var)
        bar.add_cascade(label="Replay", menu=m)

        m = self.view_menu = tk.Menu(bar, tearoff=False)
        for name in ("3D", "top", "side", "front"):
            m.add_command(label=f"View: {name}", command=lambda n=name: self.view.look_from(n))
        m.add_command(label="Fit the robot and path", command=self.view.fit)
        m.add_checkbutton(label="Follow the robot", variable=self.view.follow_var)
        self.overlays_menu = tk.Menu(m, tearoff=False)
        self.view.fill_overlay_menu(self.overlays_menu)
        m.add_cascade(label="Overlays", menu=self.overlays_menu)
        m.add_separator()
        for label, value, key in (("Every pane", "all", None), ("3D view in the whole window", "3d", "F11"),
                                  ("Plan view in the whole window", "plan", "F12")):
            m.add_radiobutton(label=label, variable=self.whole_var, value=value, accelerator=key,
                              command=lambda v=value: self.show_whole(None if v == "all" else v))
        m.add_command(label="Reset layout", command=self.layout.reset)
        bar.add_cascade(label="View", menu=m)

        m = self.tools_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="Suggest gaits…", command=self.suggest_gaits)
        bar.add_cascade(label="Tools", menu=m)

        m = self.help_menu = tk.Menu(bar, tearoff=False)
        m.add_command(label="Keys and mouse…", accelerator="F1", command=self.show_help)
        m.add_command(label="About", command=self.show_about)
        bar.add_cascade(label="Help", menu=m)
        self.root.configure(menu=bar)
        self.menubar = bar

    def _key_actions(self) -> dict:
        """The keys of ``KEYS``: (Tk sequences, action, replay key?) for each line."""
        rb = self.replay_bar
        return {
            "F5": (("<F5>",), self.start_solve, False),
            "Esc": (("<Escape>",), self.cancel_solve, False),
            "Space": (("<space>",), rb.toggle, True),
            "← / →": (("<Left>", "<Right>"), (lambda: rb.step(-1), lambda: rb.step(1)), True),
            "Home / End": (("<Home>", "<End>"), (rb.home, rb.end), True),
            "Ctrl+Z": (("<Control-z>",), self.undo, False),
            "Ctrl+Shift+Z, Ctrl+Y": (("<Control-Z>", "<Control-y>"), self.redo, False),
            "Ctrl+N / Ctrl+O": (("<Control-n>", "<Control-o>"), (self.new_scenario, self.open_dialog), False),
            "Ctrl+Shift+N": (("<Control-N>",), self.new_window, False),
            "Ctrl+S / Ctrl+Shift+S": (("<Control-s>", "<Control-S>"), (self.save, self.save_as), False),
            "Ctrl+R": (("<Control-r>",), self.save_result_dialog, False),
            "Ctrl+W": (("<Control-w>",), self.close_window, False),
            "Ctrl+Q": (("<Control-q>",), self.quit, False),
            "F11 / F12": (("<F11>", "<F12>"), (lambda: self.toggle_whole("3d"), lambda: self.toggle_whole("plan")),
                          False),
            "F1": (("<F1>",), self.show_help, False),
        }

    # One view in the whole window ---------------------------------------------------------
    def toggle_whole(self, which: str) -> None:
        """``"3d"``: the 3D view (and its replay bar) takes the whole window; ``"plan"``: the
        grid and the timeline do; the same again (or the other) goes back / switches."""
        self.show_whole(None if self.whole == which else which)

    def show_whole(self, which: str | None) -> None:
        """The panes shown: all (``None``), only the 3D view (``"3d"``) or only the plan view
        (``"plan"``). The side panel and the other view are hidden, never destroyed."""
        if which not in (None, "3d", "plan"):
            raise ValueError(f"unknown view {which!r}")
        if which == self.whole:
            return
        if self.whole is None and self.layout.done:
            self.layout.before_whole = self.layout.current()
        # back to every pane, in their places, then hide what the choice leaves out
        if self.whole is not None:
            panes = [str(p) for p in self.view_column.panes()]
            if str(self.view.frame) not in panes:
                self.view_column.insert(0, self.view.frame, weight=1)
            if str(self.lower) not in [str(p) for p in self.view_column.panes()]:
                self.view_column.add(self.lower, weight=0)
            if str(self.side_frame) not in [str(p) for p in self.upper.panes()]:
                self.upper.add(self.side_frame, weight=0)
        if which is not None:
            self.upper.forget(self.side_frame)
            self.view_column.forget(self.lower if which == "3d" else self.view.frame)
        elif self.layout.before_whole is not None:
            before, self.layout.before_whole = self.layout.before_whole, None
            self.layout.apply(before)  # the sizes the panes had
        self.whole = which
        self.whole_var.set(which or "all")

    def _bind_keys(self) -> None:
        """The keys on this window (not ``bind_all``: each window drives its own replay)."""
        self.keys = WindowKeys(self.root)
        actions = self._key_actions()
        assert set(actions) == {k for k, _ in KEYS}, "Help › Keys and the bindings differ"
        for shown, (sequences, action, replay) in actions.items():
            each = action if isinstance(action, tuple) else (action,) * len(sequences)
            for seq, act in zip(sequences, each):
                if replay:
                    self.keys.bind_replay(seq, act, press=seq == "<space>")
                else:
                    self.keys.bind(seq, act)
        bind_select_all(self.root)

    # The document ----------------------------------------------------------------------
    def _doc_changed(self, changes) -> None:
        if changes - {"plan", "attempt", "history"} and self._recovery_due is None:
            self._recovery_due = time.monotonic() + RECOVERY_DELAY
        if {"file", "name", "history", "loaded"} & changes:
            self._update_title()
            self._update_edit_menu()
        if {"plan", "loaded"} & changes:
            self._update_controls()
            if not self.replay_bar.active:
                self.grid_panel.set_playhead(None)

    def _update_title(self) -> None:
        name = Path(self.doc.path).name if self.doc.path else "untitled"
        mark = " *" if self.doc.modified else ""
        self.root.title(f"{name}{mark} — quadruped-gui")

    def _update_edit_menu(self) -> None:
        u, r = self.doc.undo_label, self.doc.redo_label
        self.edit_menu.entryconfigure(0, label=f"Undo {u}" if u else "Undo", state="normal" if u else "disabled")
        self.edit_menu.entryconfigure(1, label=f"Redo {r}" if r else "Redo", state="normal" if r else "disabled")

    def _update_controls(self) -> None:
        if not hasattr(self, "file_menu"):
            return
        ctl = controls_for(self.solve_panel.state, self.doc.plan is not None)
        self.file_menu.entryconfigure("Save result…", state="normal" if ctl.save_result else "disabled")
        self.solve_menu.entryconfigure(0, state="normal" if ctl.start else "disabled")
        self.solve_menu.entryconfigure(1, state="normal" if ctl.cancel else "disabled")

    def commit_all(self) -> bool:
        """Commit every field being typed in; False when one was refused."""
        ok = self.model_form.commit_all()
        ok = self.motion_form.commit_all() and ok
        ok = self.terrain_form.commit_all() and ok
        ok = self.solve_panel.commit_settings() and ok
        self.view.ranges_changed()
        return ok

    def refused_fields(self) -> list:
        """The fields holding a refused value: the Motion tab's, the Robot tab's, the Terrain
        tab's, the Solver tab's."""
        terrain = {"edge_smoothing": self.terrain_form.smoothing, **self.terrain_form.fields}
        forms = (self.motion_form.fields, self.model_form.fields, terrain, self.solve_panel.setting_fields)
        return [f for fields in forms for f in fields.values() if f.error]

    def undo(self) -> None:
        self.doc.undo()

    def redo(self) -> None:
        self.doc.redo()

    # Replay wiring ---------------------------------------------------------------------
    def _draw_frame(self, t: float) -> None:
        self.view.show_frame(t)
        self.grid_panel.set_playhead(t)
        self.timeline_panel.set_time(t)

    def _replay_time(self) -> float | None:
        rb = self.replay_bar
        return rb.clock.time() if rb.active and rb.clock is not None else None

    def _replay_stopped(self) -> None:
        self.grid_panel.set_playhead(None)
        self.timeline_panel.set_time(None)
        self.view.show_preview()

    def _seek(self, t: float) -> None:
        self.replay_bar.seek(t)

    # Files -----------------------------------------------------------------------------
    def _confirm_discard(self, action: str) -> bool:
        """True when there are no unsaved changes or the user lets them go (or saved)."""
        self.commit_all()
        if not self.doc.modified:
            return True
        name = Path(self.doc.path).name if self.doc.path else "the untitled scenario"
        answer = self.ask_yes_no_cancel("Unsaved changes", f"Save the changes to {name} before {action}?")
        if answer is None:
            return False
        if answer:
            return self.save()
        return True

    def load(self, scenario: Scenario, path: str | None) -> None:
        """Edit ``scenario`` (no questions asked; the menu actions ask first)."""
        self.replay_bar.stop()
        self.doc.load(scenario, path)

    def new_scenario(self) -> None:
        if self._confirm_discard("starting a new scenario"):
            self.replay_bar.stop()
            self.doc.new()

    def open_path(self, path: str) -> bool:
        try:
            scenario = load_scenario(path)
        except InputError as e:
            self.show_error("Cannot open the scenario", str(e))
            return False
        self.load(scenario, str(path))
        self.recent.add(path, "scenario")
        return True

    def open_dialog(self) -> None:
        if not self._confirm_discard("opening another scenario"):
            return
        path = self.ask_open_path("Open scenario", SCENARIO_FILETYPES)
        if path:
            self.open_path(path)

    def save(self) -> bool:
        if self.doc.path is None:
            return self.save_as()
        return self.save_to(self.doc.path)

    def save_as(self) -> bool:
        initial = Path(self.doc.path).name if self.doc.path else f"{self.doc.name}.json"
        path = self.ask_save_path("Save scenario", initial, SCENARIO_FILETYPES)
        if not path:
            return False
        return self.save_to(path)

    def save_to(self, path: str) -> bool:
        if not self.commit_all():
            self.show_error("Cannot save", "A field holds a value that was refused; see the message under it.")
            return False
        self.doc.rebase_robot(Path(path).resolve().parent)  # a robot file relative to the scenario
        scenario = self.doc.scenario()
        if scenario.name == "untitled":
            scenario.name = Path(path).stem
        try:
            save_scenario(path, scenario)
        except OSError as e:
            self.show_error("Cannot save the scenario", f"{path}: {e}")
            return False
        self.doc.mark_saved(str(path))
        self.refresh_recovery()  # saved: nothing left to recover
        self.recent.add(path, "scenario")
        return True

    def save_result_dialog(self) -> None:
        plan = self.doc.plan
        if plan is None:
            self.show_error("No result", "There is no solved motion to save yet: press START first.")
            return
        name = (plan.result.get("name") or "result") + ".result.json"
        path = self.ask_save_path("Save result", name, RESULT_FILETYPES)
        if path:
            self.save_result(path)

    def save_result(self, path: str) -> bool:
        result = file_dict(self.doc.plan.result)
        try:
            write_json_atomic(path, result)
        except (OSError, ValueError) as e:
            self.show_error("Cannot save the result", f"{path}: {e}")
            return False
        self.recent.add(path, "result")
        return True

    def import_robot_dialog(self) -> None:
        """File › Import robot…: a URDF or MJCF, then where its robot file goes (next to the
        scenario by default); the model becomes that robot (one undoable step)."""
        source = self.ask_open_path("Import robot (URDF or MJCF)", ROBOT_SOURCE_FILETYPES)
        if not source:
            return
        folder = Path(self.doc.path).parent if self.doc.path else Path(source).parent
        out = self.ask_robot_path(Path(source).stem + ".json", str(folder))
        if out:
            self.import_robot(source, out)

    def import_robot(self, source: str, out: str) -> bool:
        """Write the robot file ``out`` from ``source`` and make it the document's model."""
        from .files.robot_import import import_file
        from .model.robot_choice import model_with_robot
        try:
            imported = import_file(source, out)
        except (InputError, OSError) as e:
            self.show_error("Cannot import the robot", f"{Path(source).name}: {e}"
                            + ("\n\nOn the command line, quadruped-gui import-robot takes the pose "
                               "(--pose) and the feet (--feet)." if "--" in str(e) else ""))
            return False
        out_path = Path(out).resolve()
        base = Path(self.doc.path).resolve().parent if self.doc.path else None
        ref = str(out_path)
        if base is not None and out_path.is_relative_to(base):
            ref = out_path.relative_to(base).as_posix()
        try:  # the fields a seed and a robot share (friction, gravity, …) kept, as the Robot tab does
            model = model_with_robot(self.doc.model, ref, base)
        except InputError as e:
            self.show_error("Cannot use the imported robot", str(e))
            return False
        r = imported.robot
        self.doc.set_model(model, label=f"import robot {r.name}")
        self.model_form.offer_stand_heights()  # as choosing it in the Robot tab does
        self.solve_panel.show_message(
            f"Imported {r.name} ({r.mass:.2f} kg, stand height {r.stand_height:.3f} m) from "
            f"{Path(source).name}; wrote {Path(out).name}. Edit › Undo goes back to the previous robot.")
        return True

    def open_result_dialog(self) -> None:
        if not self._confirm_discard("opening a result (it brings its own scenario)"):
            return
        path = self.ask_open_path("Open result", RESULT_FILETYPES)
        if path:
            self.open_result(path)

    def open_result(self, path: str) -> bool:
        """A result file: its scenario goes into the editor and its plan is current."""
        try:
            result = load_result(path)
            self.replay_bar.stop()
            self.doc.open_result(result, path)
        except InputError as e:
            self.show_error("Cannot open the result", str(e))
            return False
        self.solve_panel.show_message(
            f"Opened {Path(path).name}: {result.get('message') or result.get('status', '')}")
        self.recent.add(path, "result")
        return True

    def _fill_recent(self) -> None:
        """File › Open recent: each file, opened here; then the same list, each opened in a
        new window."""
        m = self.recent_menu
        m.delete(0, "end")
        if getattr(self, "recent_new_menu", None) is None:
            self.recent_new_menu = tk.Menu(m, tearoff=False)
        mn = self.recent_new_menu
        mn.delete(0, "end")
        items = self.recent.items()
        if not items:
            m.add_command(label="(none yet)", state="disabled")
        for kind, path in items:
            label = f"{Path(path).name}   ({kind}, {Path(path).parent})"
            m.add_command(label=label, command=lambda k=kind, p=path: self.open_recent(k, p))
            mn.add_command(label=label, command=lambda k=kind, p=path: self.open_recent(k, p, new_window=True))
        if items:
            m.add_separator()
            m.add_cascade(label="In a new window", menu=mn)

    def open_recent(self, kind: str, path: str, new_window: bool = False) -> bool:
        """A recent file, opened here (after asking about unsaved changes) or in a new
        window (this one left as it is)."""
        if not new_window and not self._confirm_discard("opening another file"):
            return False
        if not Path(path).exists():
            self.recent.remove(path)
            self.show_error("Cannot open", f"{path}: the file is gone (removed from the list)")
            return False
        target = self.new_window() if new_window else self
        ok = target.open_result(path) if kind == "result" else target.open_path(path)
        if new_window and not ok:
            target.close()
        return ok

    # Help ------------------------------------------------------------------------------
    def show_help(self) -> None:
        top = tk.Toplevel(self.root)
        top.title("Keys and mouse — quadruped-gui")
        text = tk.Text(top, width=84, height=len(KEYS) + len(FIELD_KEYS) + len(MOUSE) + 7, font=("TkFixedFont", 10))
        text.pack(fill="both", expand=True)
        lines = ["Keys (anywhere in the window but in a field being typed in):"]
        lines += [f"  {k:<24} {v}" for k, v in KEYS]
        lines += ["", "Fields and focus:"]
        lines += [f"  {k:<24} {v}" for k, v in FIELD_KEYS]
        lines += ["", "Mouse:"]
        lines += [f"  {k:<30} {v}" for k, v in MOUSE]
        text.insert("1.0", "\n".join(lines))
        text.configure(state="disabled")
        ttk.Button(top, text="close", command=top.destroy).pack(pady=4)
        self.help_window = top

    def show_about(self) -> None:
        messagebox.showinfo("About", f"quadruped-gui {__version__}\nDesign, optimise and replay quadruped "
                                     "motions.", parent=self.root)

    # Solving ---------------------------------------------------------------------------
    def _warm_up(self) -> None:
        self._jobs["warm"] = None
        if not self._closing:
            try:
                self.worker.warm_up()
            except Exception:
                log.exception("could not start the solver process")
            warm_up_checker()  # the process that checks plans off the Tk thread's GIL
            preload_matplotlib()  # the timeline's, not needed for the first frame

    def start_solve(self) -> bool:
        return self.solve_panel.start()

    def cancel_solve(self) -> None:
        self.solve_panel.cancel()

    @property
    def state(self) -> AppState:
        return self.solve_panel.state

    @property
    def outcome(self) -> str:
        return self.solve_panel.outcome_text

    def suggest_gaits(self) -> SuggestDialog:
        """Tools › Suggest gaits: the dialog (one at a time) that searches in the background."""
        d = self.suggest_dialog
        if d is not None and d.top.winfo_exists():
            d.top.lift()
            return d
        self.suggest_dialog = SuggestDialog(self.root, self.doc, self.suggest_search, before_start=self.commit_all)
        return self.suggest_dialog

    # Recovery and errors --------------------------------------------------------------
    def refresh_recovery(self) -> None:
        """The recovery file now: the edits when there are unsaved ones, else none."""
        self._recovery_due = None
        if self.doc.modified:
            self.recovery.keep(self.doc.portable_dict(), self.doc.path)
        else:
            self.recovery.remove()

    def offer_recovery(self) -> bool:
        """At start: the newest edits left by a window that was killed, offered back
        (yes: they are edited here, unsaved). The file is removed either way."""
        found = left_over(self.recovery.path.parent)
        if not found:
            return False
        r = found[0]
        name = Path(r.file).name if r.file else "an untitled scenario"
        when = time.strftime("%H:%M:%S on %d %b %Y", time.localtime(r.written))
        restore = self.ask_yes_no("Recover unsaved changes",
                                  f"quadruped-gui ended at {when} with unsaved changes to {name}.\n\n"
                                  "Restore them? (No discards them.)")
        if restore:
            saved = None
            if r.file and Path(r.file).exists():
                try:
                    saved = load_scenario(r.file)
                except InputError:
                    saved = None
            self.replay_bar.stop()
            self.doc.restore(r.scenario, r.file, saved)
            self.refresh_recovery()  # this window's file holds them before the old one goes
        r.discard()
        return bool(restore)

    def _callback_failed(self, exc, value, tb) -> None:
        """An exception in a Tk callback: logged with its traceback and shown; the window
        goes on."""
        log.error("unexpected error in the window\n%s", "".join(traceback.format_exception(exc, value, tb)))
        if self._closing:
            return
        try:
            self.show_error("Unexpected error",
                            f"{exc.__name__}: {value}\n\nThe window goes on; the details are in the log "
                            f"({state_dir() / LOG_NAME}). Saving your work now is wise.")
        except Exception:
            log.exception("could not show the error")

    def end_now(self, signum: int = signal.SIGTERM) -> None:
        """A kill (SIGTERM, SIGHUP, SIGINT): every window's recovery file written at once,
        the solvers' children told to end, and this process gone, without waiting for
        anything."""
        live = self.windows.open or [self]
        try:
            for app in live:
                try:
                    app.refresh_recovery()
                except Exception:
                    log.exception("could not write a recovery file")
            try:
                live[-1].layout.save()
            except (tk.TclError, OSError):
                pass
        finally:
            stops = [getattr(a.worker, "abandon", None) for a in live] + [abandon_checker]
            for stop in stops:
                if stop is not None:
                    try:
                        stop()
                    except Exception:
                        pass
            logging.shutdown()
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError, AttributeError):
                    pass
            os._exit(0)

    # Closing ---------------------------------------------------------------------------
    def _tick(self) -> None:
        """Writes the recovery file when due; and Python runs pending signal handlers
        between Tk events only when Python code runs (where the wake-up pipe of
        ``install_signal_handlers`` is missing, an idle window would ignore SIGTERM)."""
        if self._recovery_due is not None and time.monotonic() >= self._recovery_due and not self._closing:
            self.refresh_recovery()
        self._jobs["tick"] = None if self._closing else self.root.after(TICK_MS, self._tick)

    def new_window(self, scenario: Scenario | None = None, path: str | None = None) -> "App":
        """File › New window: another window on a new scenario (or ``scenario``), with its
        own document, undo, solver and recovery file."""
        top = tk.Toplevel(self.windows.tk_root, class_="quadruped-gui")
        w, h = window_size(top.winfo_screenwidth(), top.winfo_screenheight())
        top.geometry(f"{w}x{h}")
        app = App(top, scenario, path, worker=self.windows.new_worker(), recent=self.recent,
                  windows=self.windows)
        app.suggest_search = self.suggest_search
        top.lift()
        return app

    def close_window(self) -> bool:
        """Close this window, after asking about its unsaved changes; the last one quits."""
        if self._confirm_discard("closing the window"):
            self.close()
            return True
        return False

    def quit(self) -> bool:
        """Close every window, each asked about its unsaved changes (a Cancel stops)."""
        live = self.windows.open
        for app in [self] + [a for a in live if a is not self]:
            if not app._closing and not app._confirm_discard("quitting"):
                return False
            app.close()
        return True

    def close(self) -> None:
        """End this window: loops, the solve (its process is stopped), the window. The
        last window open takes the Tk root with it (``mainloop`` returns)."""
        if self._closing:
            return
        self._closing = True
        self.recovery.remove()  # closed by the user: saved, or the changes let go
        self.layout.save()
        for job in self._jobs.values():
            if job is not None:
                try:
                    self.root.after_cancel(job)
                except tk.TclError:
                    pass
        self.solve_panel.close()
        if self.suggest_dialog is not None:
            self.suggest_dialog.close()
        self.replay_bar.close()
        for panel in (self.timeline_panel, self.report_panel, self.exports):
            panel.close()
        self.view.canvas3d.cancel_pending()
        try:
            self.worker.close()
        except Exception:
            log.exception("closing the solver failed")
        self._destroy_window()

    def _destroy_window(self) -> None:
        tk_root, others = self.windows.tk_root, self.windows.open
        try:
            if not others:
                tk_root.destroy()  # the last window: the Tk root (and mainloop) ends
            elif self.root is tk_root:
                # The first window, others open: its widgets go and the root hides.
                keep = {str(a.root) for a in others}
                for child in tk_root.winfo_children():
                    if str(child) not in keep:
                        child.destroy()
                tk_root.configure(menu="")
                tk_root.withdraw()
            else:
                self.root.destroy()
        except tk.TclError:
            pass


def window_size(screen_w: int, screen_h: int) -> tuple[int, int]:
    """The opening size of the window's inside: large, but with the menu bar, the
    title bar and a desktop panel never larger than the screen."""
    return min(1600, screen_w - 20), min(1000, screen_h - 90)


LOG_NAME = "gui.log"


def _log_to_state_dir() -> None:
    """Warnings and errors also go to ``gui.log`` in the state folder (1 MB, one old)."""
    try:
        folder = state_dir()
        folder.mkdir(parents=True, exist_ok=True)
        handler = logging.handlers.RotatingFileHandler(folder / LOG_NAME, maxBytes=1 << 20, backupCount=1,
                                                       encoding="utf-8")
    except OSError:
        return
    handler.setLevel(logging.WARNING)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logging.getLogger().addHandler(handler)


def install_signal_handlers(root: tk.Tk, app: App) -> None:
    """SIGTERM, SIGHUP and SIGINT end the window at once (``App.end_now``). Tk waits for
    events in C, where Python's handlers cannot run: the signal's byte on a wake-up
    pipe wakes Tk, and Python runs the handler as soon as the pipe's callback runs."""
    try:
        r, w = os.pipe()
        os.set_blocking(r, False)
        os.set_blocking(w, False)
        signal.set_wakeup_fd(w)

        def drain(*_):
            try:
                os.read(r, 512)
            except OSError:
                pass

        root.tk.createfilehandler(r, tk.READABLE, drain)
    except (ValueError, OSError, AttributeError, tk.TclError):  # no pipe here: the tick runs them
        pass
    for name in END_SIGNALS:
        if hasattr(signal, name):
            try:
                signal.signal(getattr(signal, name), lambda signum, _frame: app.end_now(signum))
            except (ValueError, OSError):  # not the main thread, or no signals here
                pass


def run(args: argparse.Namespace, on_ready=None) -> int:
    """Open the window (``args.scenario``, ``args.worker``); returns the exit code.
    ``on_ready(app)`` runs once the window is up (scripts that drive it)."""
    if not logging.getLogger().handlers:
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    _log_to_state_dir()
    scenario, path = None, None
    if args.scenario:
        try:
            scenario, path = load_scenario(args.scenario), args.scenario
        except InputError as e:
            print(f"quadruped-gui: {e}", file=sys.stderr)
            return 2
    try:
        root = tk.Tk(className="quadruped-gui")
    except tk.TclError as e:
        print(f"quadruped-gui: cannot open a window ({e})", file=sys.stderr)
        return 2
    scaling = getattr(args, "scaling", None)
    if scaling is not None:
        if not 0.5 <= scaling <= 4.0:
            print(f"quadruped-gui: --scaling must be between 0.5 and 4, got {scaling:g}", file=sys.stderr)
            root.destroy()
            return 2
        root.tk.call("tk", "scaling", scaling * float(root.tk.call("tk", "scaling")))
    w, h = window_size(root.winfo_screenwidth(), root.winfo_screenheight())
    root.geometry(f"{w}x{h}")
    app = App(root, scenario, path, worker_kind=args.worker)
    if path:
        app.recent.add(path, "scenario")
    install_signal_handlers(root, app)
    root.after(150, app.offer_recovery)
    if on_ready is not None:
        root.after(200, lambda: on_ready(app))
    root.mainloop()
    return 0


def main(argv: list[str] | None = None) -> int:
    """``quadruped-gui [gui] [SCENARIO] [--worker process|thread]``."""
    parser = argparse.ArgumentParser(prog="quadruped-gui", description="Open the quadruped workbench.")
    gui_arguments(parser)
    return run(parser.parse_args(argv))
