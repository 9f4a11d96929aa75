"""The window: the 3D view on the left, the menus on the right.

Left: the view strip (control sensitivity, axis ranges, visibility, simulation speed),
the 3D canvas (``canvas3d``) and the replay bar (show, pause/resume, time slider).
Right: the model and optimisation/simulation menus (a notebook) and the gait grid
(``gait_grid``). File menu: new, open, save, save as, open result, save result, quit.

Solving runs off the Tk thread (``worker``); the Tk side drains its messages in an
``after()`` loop. ``app_logic.SolveSession`` holds the app state (idle / solving /
cancelling / done) that decides which buttons are enabled. Every entry is validated
when it is committed (Return, leaving the field, START, saving): a bad value is
refused with a message next to the field and the previous value comes back.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import tkinter as tk
from pathlib import Path
from tkinter import filedialog, messagebox, ttk
from typing import Callable

import numpy as np

from . import __version__
from .app_logic import (SPEEDS, AppState, ReplayClock, SolveSession, Trajectory, cascade_timing,
                        controls_for, fmt, parse_number)
from .canvas3d import AXIS_RANGE, Canvas3D
from .scene3d import RobotPose
from .errors import InputError
from .gait import TOTAL_TIMES, GaitGrid, Timing
from .gait_grid import GaitGridEditor, grid_for_timing
from .scenario import HESSIANS, Pose, Scenario, load_json, load_scenario, save_scenario, write_json_atomic
from .srbd import Model

log = logging.getLogger(__name__)

ERROR_COLOUR = "#c62828"
POLL_MS = 40
FRAME_MS = 15
FILETYPES = [("Scenario files", "*.json"), ("All files", "*")]


def default_scenario() -> Scenario:
    """A new scenario: the default robot, 4 s of trot from (1, 1, 0.42) to (2, 1, 0.42)."""
    timing = Timing(4.0, 1.0, 0.25, 0.05)
    grid = GaitGrid(timing)
    grid.apply_preset("trot")
    return Scenario("untitled", Model(), timing, Pose((1.0, 1.0, 0.42), (0.0, 0.0, 0.0)),
                    Pose((2.0, 1.0, 0.42), (0.0, 0.0, 0.0)), grid)


DEFAULT_SOLVER_SETTINGS = {"hessian": "exact", "max_iter": 500}


class Field:
    """One validated entry: ``commit_fn(text)`` returns an error message or None.

    ``live_fn(text)`` (optional) runs on every keystroke (the preview). The error
    label sits next to the entry; on a refused value the previous text comes back.
    """

    def __init__(self, parent, name: str, commit_fn: Callable[[str], str | None],
                 live_fn: Callable[[str], None] | None = None, width: int = 12):
        self.name = name
        self.var = tk.StringVar()
        self.entry = ttk.Entry(parent, textvariable=self.var, width=width)
        self.error_var = tk.StringVar()
        self.error = ttk.Label(parent, textvariable=self.error_var, foreground=ERROR_COLOUR,
                               wraplength=260, justify="left")
        self.commit_fn = commit_fn
        self.live_fn = live_fn
        self.committed = ""
        self._quiet = False
        self.entry.bind("<Return>", lambda e: self.commit())
        self.entry.bind("<KP_Enter>", lambda e: self.commit())
        self.entry.bind("<FocusOut>", lambda e: self.commit())
        self.var.trace_add("write", self._live)

    def set(self, text: str) -> None:
        """Show and accept ``text`` (from a file, a default, "adjust I")."""
        self._quiet = True
        try:
            self.var.set(text)
        finally:
            self._quiet = False
        self.committed = text
        self.set_error("")

    def set_error(self, message: str) -> None:
        self.error_var.set(message)
        self.entry.state(["invalid"] if message else ["!invalid"])

    def _live(self, *_):
        if not self._quiet and self.live_fn is not None:
            self.live_fn(self.var.get())

    @property
    def dirty(self) -> bool:
        return self.var.get() != self.committed

    def commit(self) -> bool:
        """Validate the text; True when accepted (or unchanged)."""
        text = self.var.get()
        if text == self.committed:
            return True  # a refusal message stays until the next accepted value
        error = self.commit_fn(text)
        if error:
            shown = self.committed
            self.set(shown)
            self.set_error(f"{error} — kept {shown}")
            if self.live_fn is not None:
                self.live_fn(shown)
            return False
        self.committed = text
        self.set_error("")
        return True


class ErrorRow:
    """One message line under a row of fields, shown only while one of them has an error."""

    def __init__(self, parent, fields: list[Field], row: int, columnspan: int):
        self.fields = fields
        self.var = tk.StringVar()
        self.label = ttk.Label(parent, textvariable=self.var, foreground=ERROR_COLOUR,
                               wraplength=560, justify="left")
        self.label.grid(row=row, column=0, columnspan=columnspan, sticky="w")
        self.label.grid_remove()
        for f in fields:
            f.error = self.label
            f.error_var.trace_add("write", self._update)

    def _update(self, *_):
        text = "\n".join(f.error_var.get() for f in self.fields if f.error_var.get())
        self.var.set(text)
        if text:
            self.label.grid()
        else:
            self.label.grid_remove()


class App:
    """The application window on a ``tk.Tk`` root."""

    def __init__(self, root: tk.Tk, scenario: Scenario | None = None, path: str | None = None,
                 worker_kind: str = "process", solver: str | None = None):
        from .worker import make_solver

        self.root = root
        self.worker = make_solver(worker_kind)
        self.session = SolveSession()
        self.trajectory: Trajectory | None = None
        self.replay: ReplayClock | None = None
        self.replay_mode = False
        self.replay_stats: dict = {}
        self._poll_job = None
        self._frame_job = None
        self._closing = False
        self._slider_quiet = False
        # Dialogs (tests replace these).
        self.ask_open_path = lambda title="Open scenario": filedialog.askopenfilename(
            parent=root, title=title, filetypes=FILETYPES)
        self.ask_save_path = lambda title="Save scenario", initial="": filedialog.asksaveasfilename(
            parent=root, title=title, filetypes=FILETYPES, defaultextension=".json", initialfile=initial)
        self.ask_yes_no_cancel = lambda title, text: messagebox.askyesnocancel(title, text, parent=root)
        self.show_error = lambda title, text: messagebox.showerror(title, text, parent=root)

        scenario = scenario or default_scenario()
        self.path: str | None = path
        self.name = scenario.name
        self.extra = dict(scenario.extra)
        self.model = scenario.model
        self.timing = scenario.timing
        self.initial = scenario.initial
        self.final = scenario.final
        self._preview_initial = self.initial
        self._preview_final = self.final

        root.title("quadruped-gui")
        root.minsize(1100, 700)
        self._style()
        self._build_menu()
        paned = ttk.PanedWindow(root, orient="horizontal")
        paned.pack(fill="both", expand=True)
        left = ttk.Frame(paned, padding=4)
        right = ttk.Frame(paned, padding=4)
        paned.add(left, weight=3)
        paned.add(right, weight=2)
        self._build_view(left)
        self._build_menus(right, scenario.grid)
        self._bind_keys()
        root.protocol("WM_DELETE_WINDOW", self.quit)

        self._load_fields(scenario)
        self._saved = self.scenario().to_dict()
        self._update_title()
        self._update_controls()
        self._update_preview()
        self._fit_ranges()
        self._warm_job = root.after(400, self._warm_up)

    # ---------------------------------------------------------------------------------
    # Layout.

    def _style(self) -> None:
        style = ttk.Style(self.root)
        if "clam" in style.theme_names():
            style.theme_use("clam")
        style.configure("Head.TLabel", font=("TkDefaultFont", 10, "bold"))
        style.configure("Start.TButton", font=("TkDefaultFont", 10, "bold"))
        style.map("TEntry", fieldbackground=[("invalid", "#ffe0e0")])

    def _build_menu(self) -> None:
        bar = tk.Menu(self.root)
        self.file_menu = m = tk.Menu(bar, tearoff=False)
        m.add_command(label="New", accelerator="Ctrl+N", command=self.new_scenario)
        m.add_command(label="Open scenario…", accelerator="Ctrl+O", command=self.open_dialog)
        m.add_command(label="Save scenario", accelerator="Ctrl+S", command=self.save)
        m.add_command(label="Save scenario as…", accelerator="Ctrl+Shift+S", command=self.save_as)
        m.add_separator()
        m.add_command(label="Open result…", command=self.open_result_dialog)
        m.add_command(label="Save result…", accelerator="Ctrl+R", command=self.save_result_dialog)
        m.add_separator()
        m.add_command(label="Quit", accelerator="Ctrl+Q", command=self.quit)
        bar.add_cascade(label="File", menu=m)
        self.root.configure(menu=bar)
        self.menubar = bar

    def _bind_keys(self) -> None:
        r = self.root
        r.bind_all("<Control-n>", lambda e: self.new_scenario())
        r.bind_all("<Control-o>", lambda e: self.open_dialog())
        r.bind_all("<Control-s>", lambda e: self.save())
        r.bind_all("<Control-S>", lambda e: self.save_as())
        r.bind_all("<Control-r>", lambda e: self.save_result_dialog())
        r.bind_all("<Control-q>", lambda e: self.quit())
        r.bind_all("<F5>", lambda e: self.start_solve())
        r.bind_all("<Escape>", lambda e: self.cancel_solve())

    def _build_view(self, left) -> None:
        strip = ttk.Frame(left)
        strip.pack(fill="x")
        ttk.Label(strip, text="sensitivity").pack(side="left")
        self.sensitivity_var = tk.StringVar(value="normal")
        cb = ttk.Combobox(strip, values=("low", "normal", "high"), textvariable=self.sensitivity_var,
                          width=7, state="readonly")
        cb.pack(side="left", padx=(2, 8))
        cb.bind("<<ComboboxSelected>>", lambda e: setattr(self.canvas3d, "sensitivity",
                                                          self.sensitivity_var.get()))
        self.range_vars = []
        self.range_spins = []
        for axis, default in zip("XYZ", (5, 5, 2)):
            ttk.Label(strip, text=f"{axis}").pack(side="left")
            var = tk.StringVar(value=str(max(default, 5)))
            sp = ttk.Spinbox(strip, from_=AXIS_RANGE[0], to=AXIS_RANGE[1], increment=5, width=4,
                             textvariable=var, command=self._ranges_changed)
            sp.pack(side="left", padx=(1, 4))
            sp.bind("<Return>", lambda e: self._ranges_changed())
            sp.bind("<FocusOut>", lambda e: self._ranges_changed())
            self.range_vars.append(var)
            self.range_spins.append(sp)
        ttk.Label(strip, text="m").pack(side="left", padx=(0, 8))
        self.axes_var = tk.BooleanVar(value=True)
        self.robot_var = tk.BooleanVar(value=True)
        self.points_var = tk.BooleanVar(value=True)
        for text, var in (("axes+terrain", self.axes_var), ("robot", self.robot_var),
                          ("points", self.points_var)):
            ttk.Checkbutton(strip, text=text, variable=var, command=self._visibility_changed).pack(
                side="left", padx=(0, 4))
        ttk.Label(strip, text="speed").pack(side="left", padx=(6, 2))
        self.speed_var = tk.StringVar(value="normal")
        sp = ttk.Combobox(strip, values=tuple(SPEEDS), textvariable=self.speed_var, width=10,
                          state="readonly")
        sp.pack(side="left")
        sp.bind("<<ComboboxSelected>>", lambda e: self._speed_changed())
        self.range_error = tk.StringVar()
        ttk.Label(left, textvariable=self.range_error, foreground=ERROR_COLOUR).pack(fill="x")

        self.canvas3d = Canvas3D(left, self.model, width=640, height=600)
        self.canvas3d.frame.pack(fill="both", expand=True)
        self.canvas3d.ranges = (5.0, 5.0, 5.0)
        self.range_vars[2].set("5")

        bar = ttk.Frame(left)
        bar.pack(fill="x", pady=(4, 0))
        self.show_button = ttk.Button(bar, text="▶ show", command=self.show, width=8)
        self.show_button.pack(side="left")
        self.pause_button = ttk.Button(bar, text="pause", command=self.toggle_pause, width=8)
        self.pause_button.pack(side="left", padx=4)
        self.time_var = tk.DoubleVar(value=0.0)
        self.slider = ttk.Scale(bar, from_=0.0, to=1.0, orient="horizontal", variable=self.time_var,
                                command=self._slider_moved)
        self.slider.pack(side="left", fill="x", expand=True, padx=4)
        self.time_label_var = tk.StringVar(value="t = –")
        ttk.Label(bar, textvariable=self.time_label_var, width=20).pack(side="left")
        ttk.Label(left, text="left-drag rotates · right-drag pans · wheel zooms · double right-click "
                             "resets · hover a point for its coordinates",
                  foreground="#607080").pack(fill="x")

    def _build_menus(self, right, grid: GaitGrid) -> None:
        self.notebook = nb = ttk.Notebook(right)
        nb.pack(fill="both", expand=False)
        model_tab = ttk.Frame(nb, padding=6)
        motion_tab = ttk.Frame(nb, padding=6)
        nb.add(motion_tab, text="Optimisation / simulation")
        nb.add(model_tab, text="Quadruped model")
        self.fields: dict[str, Field] = {}
        self._build_model_tab(model_tab)
        self._build_motion_tab(motion_tab)
        gf = ttk.LabelFrame(right, text="Gait grid", padding=6)
        gf.pack(fill="both", expand=True, pady=(6, 0))
        self.grid_editor = GaitGridEditor(gf, grid, on_change=self._changed)
        self.grid_editor.frame.pack(fill="both", expand=True)

    def _row_field(self, parent, row: int, key: str, label: str, unit: str, commit, live=None,
                   col: int = 0) -> Field:
        f = Field(parent, key, commit, live)
        ttk.Label(parent, text=label).grid(row=row, column=col, sticky="w", padx=(0, 4))
        f.entry.grid(row=row, column=col + 1, sticky="w", pady=1)
        ttk.Label(parent, text=unit).grid(row=row, column=col + 2, sticky="w", padx=(2, 6))
        f.error.grid(row=row, column=col + 3, sticky="w")
        self.fields[key] = f
        return f

    MODEL_FIELDS = (
        ("mass", "mass", "kg"), ("gravity", "gravity", "m/s²"),
        ("ixx", "Ixx", "kg·m²"), ("iyy", "Iyy", "kg·m²"), ("izz", "Izz", "kg·m²"),
        ("ixy", "Ixy", "kg·m²"), ("ixz", "Ixz", "kg·m²"), ("iyz", "Iyz", "kg·m²"),
        ("lx", "body length x", "m"), ("ly", "body width y", "m"), ("lz", "body height z", "m"),
        ("lf_x", "LF foot x", "m"), ("lf_y", "LF foot y", "m"), ("leg_height", "leg height", "m"),
        ("lf_to_lh", "LF→LH distance", "m"), ("lf_to_rf", "LF→RF distance", "m"),
        ("friction", "friction μ", ""),
    )

    def _build_model_tab(self, tab) -> None:
        for row, (key, label, unit) in enumerate(self.MODEL_FIELDS):
            self._row_field(tab, row, key, label, unit,
                            commit=lambda text, k=key: self._commit_model(k, text),
                            live=lambda text, k=key: self._live_model(k, text))
        tab.columnconfigure(3, weight=1)
        buttons = ttk.Frame(tab)
        buttons.grid(row=len(self.MODEL_FIELDS), column=0, columnspan=4, sticky="w", pady=(6, 0))
        ttk.Button(buttons, text="adjust I", command=self.adjust_inertia).pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="show", command=self.show_model).pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="default", command=self.default_model).pack(side="left")
        self.model_info = tk.StringVar()
        ttk.Label(tab, textvariable=self.model_info, foreground="#455a64", wraplength=520,
                  justify="left").grid(row=len(self.MODEL_FIELDS) + 1, column=0, columnspan=4,
                                       sticky="w", pady=(4, 0))

    def _build_motion_tab(self, tab) -> None:
        timing = ttk.Frame(tab)
        timing.grid(row=0, column=0, sticky="w")
        self.timing_vars = {}
        self.timing_boxes = {}
        self.timing_info = {}
        for row, (key, label) in enumerate((("total", "total time"), ("cycle", "cycle T"),
                                            ("gait", "gait T"), ("dt", "dt"))):
            ttk.Label(timing, text=label).grid(row=row, column=0, sticky="w", padx=(0, 4))
            var = tk.StringVar()
            box = ttk.Combobox(timing, textvariable=var, width=7, state="readonly")
            box.grid(row=row, column=1, sticky="w", pady=1)
            box.bind("<<ComboboxSelected>>", lambda e, k=key: self._timing_changed(k))
            ttk.Label(timing, text="s").grid(row=row, column=2, sticky="w", padx=(2, 6))
            info = tk.StringVar()
            ttk.Label(timing, textvariable=info, foreground="#455a64").grid(row=row, column=3, sticky="w")
            self.timing_vars[key], self.timing_boxes[key], self.timing_info[key] = var, box, info
        self.timing_boxes["total"].configure(values=[f"{v:g}" for v in TOTAL_TIMES])

        poses = ttk.Frame(tab)
        poses.grid(row=1, column=0, sticky="w", pady=(8, 0))
        ttk.Label(poses, text="orientation: ZYX Euler angles (deg), rotations about the world Z, then Y, "
                              "then X axes (R = Rx·Ry·Rz)", foreground="#455a64",
                  wraplength=560).grid(row=0, column=0, columnspan=9, sticky="w")
        row = 1
        for which, title in (("initial", "initial state"), ("final", "final state")):
            ttk.Label(poses, text=title, style="Head.TLabel").grid(row=row, column=0, sticky="w",
                                                                   pady=(4, 0))
            row += 1
            for part, names, unit in (("p", "xyz", "m"), ("e", "zyx", "deg")):
                ttk.Label(poses, text="position" if part == "p" else "orientation").grid(
                    row=row, column=0, sticky="w", padx=(0, 4))
                row_fields = []
                for i, axis in enumerate(names):
                    key = f"{which}.{part}{axis}"
                    f = Field(poses, key, lambda text, k=key: self._commit_pose(k, text),
                              lambda text, w=which: self._live_pose(w), width=7)
                    ttk.Label(poses, text=axis).grid(row=row, column=1 + 2 * i, sticky="e", padx=(4, 1))
                    f.entry.grid(row=row, column=2 + 2 * i, sticky="w", pady=1)
                    self.fields[key] = f
                    row_fields.append(f)
                ttk.Label(poses, text=unit).grid(row=row, column=7, sticky="w", padx=(2, 0))
                ErrorRow(poses, row_fields, row=row + 1, columnspan=9)
                row += 2

        solve = ttk.Frame(tab)
        solve.grid(row=2, column=0, sticky="we", pady=(10, 0))
        self.start_button = ttk.Button(solve, text="START", style="Start.TButton", command=self.start_solve)
        self.start_button.grid(row=0, column=0, padx=(0, 4))
        self.cancel_button = ttk.Button(solve, text="Cancel", command=self.cancel_solve)
        self.cancel_button.grid(row=0, column=1, padx=(0, 4))
        self.show_button2 = ttk.Button(solve, text="show", command=self.show)
        self.show_button2.grid(row=0, column=2, padx=(0, 12))
        opts = ttk.Frame(solve)
        opts.grid(row=1, column=0, columnspan=4, sticky="w", pady=(4, 0))
        ttk.Label(opts, text="Hessian").grid(row=0, column=0)
        self.hessian_var = tk.StringVar(value="exact")
        self.hessian_var.trace_add("write", self._solver_settings_changed)
        ttk.Combobox(opts, values=HESSIANS, textvariable=self.hessian_var,
                     width=13, state="readonly").grid(row=0, column=1, padx=(2, 8))
        ttk.Label(opts, text="max iterations").grid(row=0, column=2)
        self.max_iter = Field(opts, "max_iter", self._commit_max_iter, width=6)
        self.max_iter.entry.grid(row=0, column=3, padx=(2, 6))
        self.max_iter.error.grid(row=0, column=4, sticky="w")
        self.max_iter.set("500")
        self.fields["max_iter"] = self.max_iter
        self.progress_var = tk.StringVar(value="")
        ttk.Label(tab, textvariable=self.progress_var, foreground="#1565c0").grid(
            row=3, column=0, sticky="w", pady=(6, 0))
        self.progress_plot = tk.Canvas(tab, width=520, height=70, background="#ffffff",
                                       highlightthickness=1, highlightbackground="#cfd8dc")
        self.progress_plot.grid(row=4, column=0, sticky="w", pady=(2, 0))
        self.outcome_var = tk.StringVar(value="")
        self.outcome_label = ttk.Label(tab, textvariable=self.outcome_var, wraplength=560, justify="left")
        self.outcome_label.grid(row=5, column=0, sticky="w", pady=(4, 0))
        self.root.after_idle(self._draw_progress)

    # ---------------------------------------------------------------------------------
    # Fields ↔ scenario.

    def _load_fields(self, scenario: Scenario) -> None:
        solver = self.extra.get("solver", {})
        self.hessian_var.set(solver.get("hessian", DEFAULT_SOLVER_SETTINGS["hessian"]))
        self.max_iter.set(str(solver.get("max_iter", DEFAULT_SOLVER_SETTINGS["max_iter"])))
        self._set_model_fields(scenario.model)
        self._set_timing_widgets(scenario.timing)
        for which, pose in (("initial", scenario.initial), ("final", scenario.final)):
            for axis, v in zip("xyz", pose.position):
                self.fields[f"{which}.p{axis}"].set(fmt(v))
            for axis, v in zip("zyx", pose.euler_zyx_deg):
                self.fields[f"{which}.e{axis}"].set(fmt(v))
        self.grid_editor.set_grid(scenario.grid)
        self._update_model_info()

    def _set_model_fields(self, model: Model) -> None:
        i = model.inertia
        values = {"mass": model.mass, "gravity": model.gravity, "ixx": i[0][0], "iyy": i[1][1],
                  "izz": i[2][2], "ixy": i[0][1], "ixz": i[0][2], "iyz": i[1][2],
                  "lx": model.body_size[0], "ly": model.body_size[1], "lz": model.body_size[2],
                  "lf_x": model.lf_xy[0], "lf_y": model.lf_xy[1], "leg_height": model.leg_height,
                  "lf_to_lh": model.lf_to_lh, "lf_to_rf": model.lf_to_rf, "friction": model.friction}
        for k, v in values.items():
            self.fields[k].set(fmt(v))

    def _model_from_texts(self, texts: dict) -> Model:
        num = {k: parse_number(label, texts[k]) for k, label, _ in self.MODEL_FIELDS}
        return Model.from_entries(
            ixx=num["ixx"], iyy=num["iyy"], izz=num["izz"], ixy=num["ixy"], ixz=num["ixz"],
            iyz=num["iyz"], mass=num["mass"], gravity=num["gravity"],
            body_size=(num["lx"], num["ly"], num["lz"]), lf_xy=(num["lf_x"], num["lf_y"]),
            leg_height=num["leg_height"], lf_to_lh=num["lf_to_lh"], lf_to_rf=num["lf_to_rf"],
            friction=num["friction"], force_limit_factor=self.model.force_limit_factor)

    def _model_texts(self, key: str | None = None, text: str | None = None) -> dict:
        texts = {k: self.fields[k].committed for k, _, _ in self.MODEL_FIELDS}
        if key is not None:
            texts[key] = text
        return texts

    def _commit_model(self, key: str, text: str) -> str | None:
        try:
            model = self._model_from_texts(self._model_texts(key, text))
        except InputError as e:
            return str(e)
        self._set_model(model)
        return None

    def _live_model(self, key: str, text: str) -> None:
        try:
            model = self._model_from_texts(self._model_texts(key, text))
        except InputError:
            model = self.model
        self.canvas3d.set_model(model)
        self._update_preview(model=model)

    def _set_model(self, model: Model) -> None:
        self.model = model
        self.canvas3d.set_model(model)
        self._update_model_info()
        self._changed()

    def _update_model_info(self) -> None:
        m = self.model
        feet = m.nominal_feet
        self.model_info.set(
            f"weight {m.weight:.1f} N · force limit ±{m.force_limit:.0f} N per component · CoM stands "
            f"{m.stand_height:.3f} m above the feet · nominal feet (body frame, m): "
            + ", ".join(f"{leg} ({f[0]:.2f}, {f[1]:.2f}, {f[2]:.2f})"
                        for leg, f in zip(("LF", "LH", "RF", "RH"), feet)))

    def adjust_inertia(self) -> None:
        """"adjust I": the inertia of a uniform box of the current mass and size."""
        if not self.commit_all():
            return
        model = self.model.with_box_inertia()
        self._set_model_fields(model)
        self._set_model(model)

    def default_model(self) -> None:
        model = Model()
        self._set_model_fields(model)
        self._set_model(model)

    def show_model(self) -> None:
        """Display the current model: a summary window and the robot in view."""
        self.commit_all()
        m = self.model
        top = tk.Toplevel(self.root)
        top.title("Robot model")
        text = tk.Text(top, width=72, height=22, font=("TkFixedFont", 10))
        text.pack(fill="both", expand=True)
        inertia = "\n".join("    [" + ", ".join(f"{v:11.6f}" for v in row) + "]" for row in m.inertia)
        lines = [f"mass {m.mass:g} kg, gravity {m.gravity:g} m/s², friction μ {m.friction:g}",
                 f"body size {m.body_size[0]:g} × {m.body_size[1]:g} × {m.body_size[2]:g} m, "
                 f"leg height {m.leg_height:g} m (CoM {m.stand_height:g} m above the feet)",
                 "inertia (body frame, kg·m²):", inertia,
                 "nominal feet relative to the CoM (body frame, m) and kinematic boxes:"]
        for leg, f, lo, hi in zip(("LF", "LH", "RF", "RH"), m.nominal_feet, m.foot_lower, m.foot_upper):
            lines.append(f"  {leg}: ({f[0]:6.3f}, {f[1]:6.3f}, {f[2]:6.3f})   box x [{lo[0]:.3f}, {hi[0]:.3f}]"
                         f" y [{lo[1]:.3f}, {hi[1]:.3f}] z [{lo[2]:.3f}, {hi[2]:.3f}]")
        lines.append(f"force limit ±{m.force_limit:.1f} N per component ({m.force_limit_factor:g} m g)")
        text.insert("1.0", "\n".join(lines))
        text.configure(state="disabled")
        ttk.Button(top, text="close", command=top.destroy).pack(pady=4)
        self.model_window = top
        self.stop_replay(to_preview=True)

    # Timing --------------------------------------------------------------------------
    def _set_timing_widgets(self, timing: Timing) -> None:
        _, offered = cascade_timing(timing.total_time, timing.cycle_period, timing.gait_period, timing.dt)
        self.timing = timing
        self.timing_vars["total"].set(f"{timing.total_time:g}")
        for key, value in (("cycle", timing.cycle_period), ("gait", timing.gait_period), ("dt", timing.dt)):
            values = offered[key]
            self.timing_boxes[key].configure(values=[f"{v:g}" for v in values])
            self.timing_vars[key].set(f"{value:g}")
        self.timing_info["total"].set("")
        self.timing_info["cycle"].set(f"= {timing.n_cycles} cycle{'s' if timing.n_cycles != 1 else ''}")
        self.timing_info["gait"].set(f"= {timing.n_slots} gait slots ({timing.slots_per_cycle} per cycle)")
        self.timing_info["dt"].set(f"= {timing.n_knots} knots, {37 * timing.n_knots - 12} variables")

    def _timing_changed(self, key: str) -> None:
        try:
            vals = [float(self.timing_vars[k].get()) for k in ("total", "cycle", "gait", "dt")]
            timing, _ = cascade_timing(*vals)
        except (InputError, ValueError) as e:
            self.timing_info[key].set(str(e))
            self._set_timing_widgets(self.timing)
            return
        self.set_timing(timing)

    def set_timing(self, timing: Timing) -> None:
        """Change the timing; the gait grid keeps its cells by time."""
        self._set_timing_widgets(timing)
        self.grid_editor.set_grid(grid_for_timing(self.grid_editor.grid, timing))
        self._changed()

    # Poses ---------------------------------------------------------------------------
    def _pose_texts(self, which: str, key: str | None = None, text: str | None = None,
                    live: bool = False) -> dict:
        out = {}
        for part, names in (("p", "xyz"), ("e", "zyx")):
            for axis in names:
                k = f"{which}.{part}{axis}"
                out[k] = self.fields[k].var.get() if live else self.fields[k].committed
        if key is not None:
            out[key] = text
        return out

    def _pose_from_texts(self, which: str, texts: dict) -> Pose:
        pos = [parse_number(f"{which} position {a}", texts[f"{which}.p{a}"]) for a in "xyz"]
        eul = [parse_number(f"{which} orientation {a}", texts[f"{which}.e{a}"]) for a in "zyx"]
        if pos[2] <= 0.0:
            raise InputError(f"{which} position z: the CoM must be above the ground (z > 0), got {pos[2]:g}")
        return Pose(tuple(pos), tuple(eul))

    def _commit_pose(self, key: str, text: str) -> str | None:
        which = key.split(".")[0]
        try:
            pose = self._pose_from_texts(which, self._pose_texts(which, key, text))
        except InputError as e:
            return str(e)
        setattr(self, which, pose)
        self._changed()
        self._live_pose(which)
        return None

    def _live_pose(self, which: str) -> None:
        """Preview: the robot moves as the user types (valid texts only)."""
        try:
            pose = self._pose_from_texts(which, self._pose_texts(which, live=True))
        except InputError:
            pose = getattr(self, which)
        if which == "initial":
            self._preview_initial = pose
        else:
            self._preview_final = pose
        self.stop_replay(to_preview=True)

    def _update_preview(self, model: Model | None = None) -> None:
        if self.replay_mode:
            return
        model = model or self.model
        robots = [RobotPose.standing(model, self._preview_final.position, self._preview_final.quat, ghost=True),
                  RobotPose.standing(model, self._preview_initial.position, self._preview_initial.quat)]
        self.canvas3d.set_robots(robots, self._path_for_preview())

    def _path_for_preview(self) -> np.ndarray | None:
        """The solved CoM path, while it still joins the start and goal being previewed."""
        if self.trajectory is None:
            return None
        path = self.trajectory.com_path()
        if (np.allclose(path[0], self._preview_initial.position, atol=1e-6)
                and np.allclose(path[-1], self._preview_final.position, atol=1e-6)):
            return path
        return None

    def _commit_max_iter(self, text: str) -> str | None:
        try:
            v = parse_number("max iterations", text, lo=1, hi=100000)
        except InputError as e:
            return str(e)
        if v != int(v):
            return "max iterations: must be a whole number"
        self.root.after_idle(self._solver_settings_changed)  # once the field holds the new value
        return None

    def _solver_settings_changed(self, *_) -> None:
        if hasattr(self, "_saved"):  # the solver settings are saved with the scenario
            self._update_title()

    def commit_all(self) -> bool:
        """Commit every field being edited; False when one was refused."""
        ok = True
        for f in self.fields.values():
            if f.dirty:
                ok = f.commit() and ok
        self._ranges_changed()
        return ok

    # View strip ----------------------------------------------------------------------
    def _ranges_changed(self) -> None:
        ranges = []
        errors = []
        for axis, var in zip("XYZ", self.range_vars):
            try:
                ranges.append(parse_number(f"{axis} range", var.get(), lo=AXIS_RANGE[0], hi=AXIS_RANGE[1]))
            except InputError as e:
                errors.append(str(e))
                ranges.append(None)
        current = self.canvas3d.ranges
        for i, var in enumerate(self.range_vars):
            if ranges[i] is None:
                var.set(f"{current[i]:g}")
                ranges[i] = current[i]
        self.range_error.set("; ".join(errors) + (" — kept the previous range" if errors else ""))
        self.canvas3d.set_ranges(ranges)

    def _visibility_changed(self) -> None:
        self.canvas3d.set_visibility(axes=self.axes_var.get(), robot=self.robot_var.get(),
                                     points=self.points_var.get())

    def _speed_changed(self) -> None:
        if self.replay is not None:
            self.replay.set_speed(SPEEDS[self.speed_var.get()])

    # ---------------------------------------------------------------------------------
    # The scenario and files.

    def scenario(self) -> Scenario:
        """The scenario as committed in the fields (with the solver settings)."""
        extra = dict(self.extra)
        solver = self.solve_options()
        if "solver" in extra or solver != DEFAULT_SOLVER_SETTINGS:
            extra["solver"] = solver
        return Scenario(self.name, self.model, self.timing, self.initial, self.final,
                        self.grid_editor.grid.copy(), extra)

    @property
    def modified(self) -> bool:
        return self.scenario().to_dict() != self._saved

    def _changed(self) -> None:
        self._update_title()
        self._update_preview()

    def _update_title(self) -> None:
        name = Path(self.path).name if self.path else "untitled"
        mark = " *" if self.modified else ""
        self.root.title(f"{name}{mark} — quadruped-gui")

    def _confirm_discard(self, action: str) -> bool:
        """True when there are no unsaved changes or the user lets them go (or saved)."""
        self.commit_all()
        if not self.modified:
            return True
        name = Path(self.path).name if self.path else "the untitled scenario"
        answer = self.ask_yes_no_cancel("Unsaved changes", f"Save the changes to {name} before {action}?")
        if answer is None:
            return False
        if answer:
            return self.save()
        return True

    def load(self, scenario: Scenario, path: str | None) -> None:
        self.stop_replay(to_preview=True)
        self.path = path
        self.name = scenario.name
        self.extra = dict(scenario.extra)
        self.model = scenario.model
        self.initial = self._preview_initial = scenario.initial
        self.final = self._preview_final = scenario.final
        self.canvas3d.set_model(self.model)
        self._load_fields(scenario)
        self._saved = self.scenario().to_dict()
        self._changed()
        self._fit_ranges()

    def _fit_ranges(self) -> None:
        """Axis ranges that hold the start and goal (at least 5 m, in steps of 5)."""
        pts = np.array([self.initial.position, self.final.position])
        need = np.maximum(5.0, np.ceil((pts.max(axis=0) + 1.0) / 5.0) * 5.0)
        need = np.minimum(need, AXIS_RANGE[1])
        ranges = tuple(max(c, n) for c, n in zip(self.canvas3d.ranges, need))
        for var, r in zip(self.range_vars, ranges):
            var.set(f"{r:g}")
        self.canvas3d.set_ranges(ranges)

    def new_scenario(self) -> None:
        if self._confirm_discard("starting a new scenario"):
            self.load(default_scenario(), None)

    def open_path(self, path: str) -> bool:
        try:
            scenario = load_scenario(path)
        except InputError as e:
            self.show_error("Cannot open the scenario", str(e))
            return False
        self.load(scenario, str(path))
        return True

    def open_dialog(self) -> None:
        if not self._confirm_discard("opening another scenario"):
            return
        path = self.ask_open_path()
        if path:
            self.open_path(path)

    def save(self) -> bool:
        if self.path is None:
            return self.save_as()
        return self.save_to(self.path)

    def save_as(self) -> bool:
        path = self.ask_save_path("Save scenario", Path(self.path).name if self.path else f"{self.name}.json")
        if not path:
            return False
        return self.save_to(path)

    def save_to(self, path: str) -> bool:
        if not self.commit_all():
            self.show_error("Cannot save", "A field holds a value that was refused; see the message next to it.")
            return False
        scenario = self.scenario()
        if self.name == "untitled" and path:
            scenario.name = self.name = Path(path).stem
        try:
            save_scenario(path, scenario)
        except OSError as e:
            self.show_error("Cannot save the scenario", f"{path}: {e}")
            return False
        self.path = str(path)
        self._saved = self.scenario().to_dict()
        self._update_title()
        return True

    def save_result_dialog(self) -> None:
        if self.trajectory is None or self.trajectory.result is None:
            self.show_error("No result", "There is no solved motion to save yet: press START first.")
            return
        name = (self.trajectory.result.get("name") or "result") + ".result.json"
        path = self.ask_save_path("Save result", name)
        if path:
            self.save_result(path)

    def save_result(self, path: str) -> bool:
        result = {k: v for k, v in self.trajectory.result.items() if k not in ("arrays", "scenario_obj")}
        try:
            write_json_atomic(path, result)
        except (OSError, ValueError) as e:
            self.show_error("Cannot save the result", f"{path}: {e}")
            return False
        return True

    def open_result_dialog(self) -> None:
        path = self.ask_open_path("Open result")
        if path:
            self.open_result(path)

    def open_result(self, path: str) -> bool:
        """Load a result file for replay (the scenario in the editor stays as it is)."""
        try:
            try:
                from .results import load_result
                result = load_result(path)
            except ImportError:
                result = load_json(path, "result file")
            trajectory = Trajectory.from_result(result)
        except InputError as e:
            self.show_error("Cannot open the result", str(e))
            return False
        self.set_trajectory(trajectory)
        self.outcome_var.set(f"Loaded {Path(path).name}: {result.get('message') or result.get('status', '')}")
        return True

    # ---------------------------------------------------------------------------------
    # Solving.

    def _warm_up(self) -> None:
        self._warm_job = None
        if not self._closing:
            try:
                self.worker.warm_up()
            except Exception:
                log.exception("could not start the solver process")

    def solve_options(self) -> dict:
        return {"hessian": self.hessian_var.get(), "max_iter": int(float(self.max_iter.committed))}

    def start_solve(self) -> bool:
        if not controls_for(self.session.state, self.trajectory is not None).start:
            return False
        if not self.commit_all():
            self.outcome_var.set("A field holds a value that was refused; fix it before START.")
            return False
        scenario = self.scenario()
        from .trajopt import check_gait  # numpy only; cyipopt is imported by the solve

        try:
            check_gait(scenario)
        except InputError as e:
            self.outcome_var.set(f"Cannot solve: {e}")
            return False
        self.session.start()
        try:
            self.worker.start(scenario.to_dict(), self.solve_options())
        except Exception as e:
            log.exception("could not start the solve")
            self.session.handle(("error", f"could not start the solver: {e}"))
            self._show_outcome()
            return False
        self.outcome_var.set("")
        self.progress_plot.delete("all")
        self._update_controls()
        self._poll()
        return True

    def cancel_solve(self) -> None:
        if self.session.cancel():
            self.worker.cancel()
            self._update_controls()
            self.progress_var.set(self.session.progress_text())

    def _poll(self) -> None:
        self._poll_job = None
        if self._closing:
            return
        for msg in self.worker.poll():
            verdict = self.session.handle(msg)
            if verdict == "accepted":
                try:
                    self.set_trajectory(Trajectory.from_result(self.session.result))
                except InputError as e:
                    self.session.outcome += f" (cannot replay it: {e})"
            if verdict is not None:
                self._show_outcome()
        if self.session.state in (AppState.SOLVING, AppState.CANCELLING):
            self.progress_var.set(self.session.progress_text())
            self._draw_progress()
            self._poll_job = self.root.after(POLL_MS, self._poll)
        else:
            self._update_controls()

    def _show_outcome(self) -> None:
        s = self.session
        last = f" ({s.iteration} iterations, {s.elapsed:.1f} s)" if s.history else ""
        self.progress_var.set(f"solve ended{last}")
        self.outcome_var.set(s.outcome)
        self._draw_progress()
        self._update_controls()

    def _draw_progress(self) -> None:
        """log10(primal infeasibility) against iteration, in the small plot."""
        c = self.progress_plot
        h = self.session.history
        c.delete("all")
        w, ht = int(c["width"]), int(c["height"])
        if len(h) < 1:
            c.create_text(w / 2, ht / 2, text="primal infeasibility per iteration (while solving)",
                          fill="#90a4ae", font=("TkDefaultFont", 8))
            return
        its = np.array([r[0] for r in h], float)
        pr = np.log10(np.maximum([r[1] for r in h], 1e-16))
        lo, hi = min(pr.min(), -8.0), max(pr.max(), 0.0)
        xs = 30 + (w - 36) * its / max(its.max(), 1.0)
        ys = 6 + (ht - 14) * (hi - pr) / max(hi - lo, 1e-9)
        c.create_text(2, 6, text=f"1e{hi:.0f}", anchor="nw", font=("TkDefaultFont", 7), fill="#607080")
        c.create_text(2, ht - 4, text=f"1e{lo:.0f}", anchor="sw", font=("TkDefaultFont", 7), fill="#607080")
        if len(xs) >= 2:
            c.create_line(*np.column_stack([xs, ys]).ravel(), fill="#1565c0", width=2)
        else:
            c.create_oval(xs[0] - 2, ys[0] - 2, xs[0] + 2, ys[0] + 2, fill="#1565c0")

    def _update_controls(self) -> None:
        ctl = controls_for(self.session.state, self.trajectory is not None)
        for button, on in ((self.start_button, ctl.start), (self.cancel_button, ctl.cancel),
                           (self.show_button, ctl.show), (self.show_button2, ctl.show),
                           (self.pause_button, ctl.show)):
            button.state(["!disabled"] if on else ["disabled"])
        self.file_menu.entryconfigure("Save result…", state="normal" if ctl.save_result else "disabled")

    @property
    def state(self) -> AppState:
        return self.session.state

    # ---------------------------------------------------------------------------------
    # Replay.

    def set_trajectory(self, trajectory: Trajectory) -> None:
        self.stop_replay(to_preview=False)
        self.trajectory = trajectory
        self.replay = ReplayClock(trajectory.duration, SPEEDS[self.speed_var.get()])
        self.slider.configure(to=max(trajectory.duration, 1e-6))
        self.replay_mode = True
        self._draw_replay_frame(0.0)
        self._update_controls()

    def show(self) -> None:
        """Replay from the start at the chosen speed."""
        if self.trajectory is None:
            return
        self.replay.set_speed(SPEEDS[self.speed_var.get()])
        self.replay_mode = True
        self.replay.play(0.0)
        self.replay_stats = {"frames": 0, "wall_start": time.perf_counter(), "speed": self.replay.speed}
        self.pause_button.configure(text="pause")
        self._schedule_frame()

    def toggle_pause(self) -> None:
        if self.replay is None:
            return
        if self.replay.playing:
            self.replay.pause()
            self.pause_button.configure(text="resume")
            self._cancel_frame()
        else:
            self.replay_mode = True
            self.replay.play()
            self.replay_stats = {"frames": 0, "wall_start": time.perf_counter(), "speed": self.replay.speed}
            self.pause_button.configure(text="pause")
            self._schedule_frame()

    def _schedule_frame(self) -> None:
        self._cancel_frame()
        self._frame_job = self.root.after(1, self._frame)

    def _cancel_frame(self) -> None:
        if self._frame_job is not None:
            self.root.after_cancel(self._frame_job)
            self._frame_job = None

    def _frame(self) -> None:
        self._frame_job = None
        if self._closing or self.replay is None:
            return
        t = self.replay.time()
        self._draw_replay_frame(t)
        self.replay_stats["frames"] = self.replay_stats.get("frames", 0) + 1
        if t >= self.replay.duration - 1e-12:  # judged on the drawn time, so the end is drawn
            self.replay.pause()
            self.replay_stats["wall_end"] = time.perf_counter()
            self.pause_button.configure(text="resume")
            return
        # Land the last frame on the motion's end rather than up to a frame late.
        left_ms = (self.replay.duration - self.replay.time()) / max(self.replay.speed, 1e-9) * 1000.0
        delay = int(max(1, min(FRAME_MS, left_ms)))
        self._frame_job = self.root.after(delay, self._frame)

    def _draw_replay_frame(self, t: float) -> None:
        pos, quat, feet, contact = self.trajectory.sample(t)
        self.canvas3d.robots = [RobotPose(tuple(pos), tuple(quat), tuple(map(tuple, feet)),
                                          tuple(bool(c) for c in contact))]
        self.canvas3d.path = self.trajectory.com_path()
        self.canvas3d.cancel_pending()
        self.canvas3d.draw()
        self._slider_quiet = True
        try:
            self.time_var.set(t)
        finally:
            self._slider_quiet = False
        self.time_label_var.set(f"t = {t:5.2f} / {self.trajectory.duration:.2f} s")

    def _slider_moved(self, value) -> None:
        if self._slider_quiet or self.trajectory is None:
            return
        t = float(value)
        self.replay_mode = True
        self.replay.seek(t)
        if not self.replay.playing:
            self._draw_replay_frame(t)

    def stop_replay(self, to_preview: bool = True) -> None:
        self._cancel_frame()
        if self.replay is not None and self.replay.playing:
            self.replay.pause()
            self.pause_button.configure(text="resume")
        if to_preview:
            self.replay_mode = False
            self._update_preview()

    # ---------------------------------------------------------------------------------
    # Closing.

    def quit(self) -> None:
        if not self._confirm_discard("quitting"):
            return
        self.close()

    def close(self) -> None:
        """End everything: loops, the solve (its process is stopped), the window."""
        if self._closing:
            return
        self._closing = True
        for job in (self._poll_job, self._frame_job, self._warm_job):
            if job is not None:
                try:
                    self.root.after_cancel(job)
                except tk.TclError:
                    pass
        self._poll_job = self._frame_job = None
        self.canvas3d.cancel_pending()
        try:
            self.worker.close()
        except Exception:
            log.exception("closing the solver failed")
        try:
            self.root.destroy()
        except tk.TclError:
            pass


def main(argv: list[str] | None = None) -> int:
    """Open the window (optionally on a scenario file); returns the exit code."""
    parser = argparse.ArgumentParser(prog="quadruped-gui", description="Open the quadruped workbench.")
    parser.add_argument("scenario", nargs="?", help="a scenario file to open")
    parser.add_argument("--worker", choices=("process", "thread"), default="process",
                        help="run the solver in a child process (default) or a thread")
    parser.add_argument("--version", action="version", version=f"quadruped-gui {__version__}")
    args = parser.parse_args(argv)
    if not logging.getLogger().handlers:
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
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
    w = min(1560, root.winfo_screenwidth() - 40)
    h = min(960, root.winfo_screenheight() - 80)
    root.geometry(f"{w}x{h}")
    app = App(root, scenario, path, worker_kind=args.worker)
    try:  # a polite kill closes like the window's close button (without asking)
        import signal

        signal.signal(signal.SIGTERM, lambda *_: root.after(0, app.close))
    except (ValueError, OSError):  # not the main thread, or no signals here
        pass
    root.mainloop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
