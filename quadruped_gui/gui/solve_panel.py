"""The solve panel: START / Cancel, the solver settings (one widget per row of
``solver_settings.SOLVER_SETTINGS``), the progress line and plot, and the outcome.

It runs the solve through a worker (``worker.make_solver``) and drains the worker's
messages in an ``after()`` loop; a converged result becomes the document's plan,
together with the scenario that was sent. A plan that no longer matches the edited
scenario is announced here as out of date.

START solves warm from the document's plan when there is one (it is mapped onto the
edited scenario's knots; ``warm_start_source()``), unless "cold" is ticked. The
"live" toggle (``gui/live.py``) re-solves by itself after pose edits.
"""

from __future__ import annotations

import logging
import tkinter as tk
from tkinter import ttk
from typing import Callable

import numpy as np

from .logic import AppState, SolveSession, controls_for
from ..errors import InputError
from ..schedule.reach import refuse_unreachable_poses
from ..files.solver_settings import SOLVER_SETTINGS
from ..schedule.gait import refuse_impossible_gait
from .document import Document
from .live import LiveMode
from .widgets import STALE_COLOUR, Field, MessageLine, Tooltip, commit_fields, reveal

log = logging.getLogger(__name__)

POLL_MS = 40
SETTINGS_PER_LINE = 2  # the solver settings under START, so that they fit the side panel at 1366 × 768
LABEL_CHARS = max(len(s.label) for s in SOLVER_SETTINGS if not s.is_switch)  # (the Solver tab's label column)
STALE_TEXT = "The plan is for the previous edits — START to update it."


class SolvePanel:
    """In ``self.frame``. ``commit_all()`` commits every field being typed in (False
    when one was refused); ``on_state()`` runs when the state (idle / solving /
    cancelling / done) changes, so the shell can enable its menu entries."""

    def __init__(self, parent, doc: Document, worker, commit_all: Callable[[], bool] = lambda: True,
                 on_state: Callable[[], None] = lambda: None, settings_parent=None,
                 refused: Callable[[], list] | None = None):
        self.doc, self.worker = doc, worker
        self.commit_all, self.on_state = commit_all, on_state
        # The fields holding a refused value, in the window's order (START names the first).
        self.refused = refused or (lambda: [f for f in self.setting_fields.values() if f.error])
        self.session = SolveSession()
        self._sent: dict | None = None
        self._loads = 0  # scenarios opened so far; a solve belongs to the one open at its START
        self._started_at_load = 0
        self._poll_job = None
        self._closed = False
        self.result_listeners: list[Callable[[dict], None]] = []  # fn(result) for every ended solve
        self.frame = f = ttk.Frame(parent, padding=(6, 2))
        buttons = ttk.Frame(f)
        buttons.grid(row=0, column=0, sticky="w")
        # Narrower than ttk's 11 characters: the row (with live and cold) fits a side panel
        # 360 px wide, as at 1024 px.
        self.start_button = ttk.Button(buttons, text="START", style="Start.TButton", command=self.start,
                                       width=-8)
        self.start_button.pack(side="left", padx=(0, 4))
        Tooltip(self.start_button, "Solve the scenario as it stands (F5)")
        self.cancel_button = ttk.Button(buttons, text="Cancel", command=self.cancel, width=-8)
        self.cancel_button.pack(side="left", padx=(0, 8))
        Tooltip(self.cancel_button, "Stop the solve (Esc)")
        self.live = LiveMode(self, buttons)
        self.cold_var = tk.BooleanVar(value=False)
        b = ttk.Checkbutton(buttons, text="cold", variable=self.cold_var)
        b.pack(side="left", padx=(0, 6))
        Tooltip(b, "Solve from the initial guess, not warm from the current (out-of-date) plan")
        self.controls_row = buttons  # START, Cancel, live, cold
        self.messages = MessageLine(f, lines=2, width=420)
        self.setting_vars: dict[str, tk.StringVar] = {}
        self.setting_fields: dict[str, Field] = {}
        self.setting_boxes: dict[str, ttk.Combobox] = {}
        #: the switches (a setting whose default is a bool): their variables and check boxes
        self.setting_switches: dict[str, tk.BooleanVar] = {}
        self.setting_checks: dict[str, ttk.Checkbutton] = {}
        # The settings: under START, or in a frame of their own (the window's Solver tab)
        # with their own message line under them, next to the field refused.
        own = settings_parent is not None
        self.settings_frame = settings_parent if own else f
        self.settings_messages = MessageLine(settings_parent, lines=2, width=420) if own else self.messages
        self.settings_row = buttons = ttk.Frame(self.settings_frame)  # room for more settings
        if own:
            buttons.pack(side="top", anchor="w", fill="x", pady=(3, 0))
            self.settings_messages.frame.pack(side="top", fill="x")
        else:
            buttons.grid(row=1, column=0, sticky="w", pady=(3, 0))
        # In the Solver tab one setting a row, its label in a column of its own (two a line
        # cut the widest at 1024 × 640); under START two a line.
        per_line = 1 if own else SETTINGS_PER_LINE
        line = None
        for i, s in enumerate(SOLVER_SETTINGS):  # one widget per setting
            if i % per_line == 0:
                line = ttk.Frame(buttons)
                line.pack(side="top", anchor="w", pady=1)
            if s.is_switch:  # a check box with its label
                var = tk.BooleanVar(value=bool(doc.settings[s.key]))
                check = ttk.Checkbutton(line, text=s.label, variable=var,
                                        command=lambda k=s.key: self._switch(k))
                check.pack(side="left", padx=(0, 8))
                self.setting_switches[s.key], self.setting_checks[s.key] = var, check
                Tooltip(check, s.help)
                continue
            label = ttk.Label(line, text=s.label)
            if own:
                label.configure(width=LABEL_CHARS)
            label.pack(side="left", padx=(0, 2))
            if s.choices is not None:
                var = tk.StringVar(value=str(doc.settings[s.key]))
                box = ttk.Combobox(line, values=s.choices, textvariable=var, state="readonly",
                                   width=max(len(c) for c in s.choices) + 1)
                box.pack(side="left", padx=(0, 8))
                box.bind("<<ComboboxSelected>>", lambda e, k=s.key: self._choice(k))
                self.setting_vars[s.key], self.setting_boxes[s.key] = var, box
            else:
                field = Field(line, s.key, lambda text, st=s: self._typed(st, text), self.settings_messages,
                              width=6)
                field.entry.pack(side="left", padx=(0, 8))
                field.set(str(doc.settings[s.key]))
                field.label = f"Solver › {s.label}"
                self.setting_fields[s.key] = field
            Tooltip(line.winfo_children()[-1], s.help)
        if not own:
            self.messages.frame.grid(row=2, column=0, sticky="we")
        self.progress_var = tk.StringVar(value="")
        self.progress_label = progress = ttk.Label(f, textvariable=self.progress_var, foreground="#1565c0",
                                                   justify="left")
        progress.grid(row=3, column=0, sticky="w")
        # (wrapped to the panel's width: at 1024 × 640 a solve's line is wider than the panel)
        f.bind("<Configure>", lambda e: progress.configure(wraplength=max(120, e.width - 24)), add="+")
        self.plot = tk.Canvas(f, width=420, height=32, background="#ffffff", highlightthickness=1,
                              highlightbackground="#cfd8dc")
        self.plot.grid(row=4, column=0, sticky="we", pady=(2, 0))
        self.outcome = MessageLine(f, lines=3, width=420, colour="#263238", grow=True)
        self.outcome.frame.grid(row=5, column=0, sticky="we", pady=(2, 0))
        self.stale_var = tk.StringVar(value="")
        self.stale_label = ttk.Label(f, textvariable=self.stale_var, foreground=STALE_COLOUR)
        self.stale_label.grid(row=3, column=0, sticky="e")  # on the progress line's right
        f.columnconfigure(0, weight=1)
        self.plot.bind("<Configure>", lambda e: self._draw_progress())
        doc.subscribe(self._changed)
        self._update_controls()

    # State -----------------------------------------------------------------------------
    @property
    def state(self) -> AppState:
        return self.session.state

    @property
    def sent(self) -> dict | None:
        """The scenario dict of the last START (the solve running or last run)."""
        return self._sent

    @property
    def outcome_text(self) -> str:
        return self.outcome.get()

    def show_message(self, text: str) -> None:
        """Text in the outcome box (an opened result says what it was)."""
        self.outcome.set("outcome", text)

    def _changed(self, changes) -> None:
        if "settings" in changes:
            for key, value in self.doc.settings.items():
                if key in self.setting_switches:
                    self.setting_switches[key].set(bool(value))
                elif key in self.setting_vars:
                    self.setting_vars[key].set(str(value))
                elif key in self.setting_fields and self.setting_fields[key].committed != str(value):
                    self.setting_fields[key].set(str(value))
        if "loaded" in changes:
            self._loads += 1
        if "loaded" in changes and self.state not in (AppState.SOLVING, AppState.CANCELLING):
            self.session = SolveSession()
            self.show_message("")
            self.progress_var.set("")
            self._draw_progress()
        if "plan" in changes or "loaded" in changes:
            stale = self.doc.plan is not None and not self.doc.plan_current
            self.stale_var.set(STALE_TEXT if stale else "")
            self._update_controls()

    def _choice(self, key: str) -> None:
        self.doc.set_setting(key, self.setting_vars[key].get())

    def _switch(self, key: str) -> None:
        self.doc.set_setting(key, bool(self.setting_switches[key].get()))

    def _typed(self, setting, text: str) -> str | None:
        try:
            value = setting.parse(text)
        except InputError as e:
            return str(e)
        self.doc.set_setting(setting.key, value)
        return None

    def commit_settings(self) -> bool:
        return commit_fields(self.setting_fields.values())

    def _update_controls(self) -> None:
        ctl = controls_for(self.session.state, self.doc.plan is not None)
        self.start_button.state(["!disabled"] if ctl.start else ["disabled"])
        self.cancel_button.state(["!disabled"] if ctl.cancel else ["disabled"])
        self.on_state()

    # Solving ---------------------------------------------------------------------------
    def start(self) -> bool:
        if not controls_for(self.session.state, False).start:
            return False
        if not (self.commit_all() and self.commit_settings()):
            self.refuse_start()
            return False
        scenario = self.doc.scenario()
        try:
            refuse_impossible_gait(scenario.grid)
            refuse_unreachable_poses(scenario)  # the legs must reach the ground at the start and goal
        except InputError as e:
            self.show_message(f"Cannot solve: {e}")
            return False
        # The plan's key and the solver alike: a robot file by its absolute path (the solver's
        # process may not share our folder; ``Document.key`` names it so too).
        self._sent = scenario.to_dict(portable=True)
        sent = self._sent
        self._started_at_load = self._loads
        warm = self.warm_start_source()
        self.session.start()
        self.session.result = None
        try:
            if warm is None:
                self.worker.start(sent, self.doc.settings)
            else:
                self.worker.start(sent, self.doc.settings, warm_start=warm)
        except Exception as e:
            log.exception("could not start the solve")
            self.session.handle(("error", f"could not start the solver: {e}"))
            self._show_outcome()
            return False
        self.show_message("")
        self._draw_progress()
        self._update_controls()
        self._poll()
        return True

    def refuse_start(self) -> None:
        """START refused for a field: the message names it, and it comes into view (its
        tab, scrolled to, with the keyboard focus) with its own message under it."""
        fields = self.refused()
        if not fields:
            self.show_message("A field holds a value that was refused; fix it before START.")
            return
        f = fields[0]
        self.show_message(f"{f.label}: {f.error}. Fix it before START.")
        reveal(f.entry, f.messages.frame)
        f.entry.focus_set()

    def warm_start_source(self) -> dict | None:
        """The result dict START solves warm from: the document's plan (current or for
        earlier edits) unless "cold" is ticked or there is none."""
        plan = self.doc.plan
        if self.cold_var.get() or plan is None or not isinstance(plan.result, dict):
            return None
        if "x" not in plan.result or "t" not in plan.result:
            return None
        return plan.result

    def cancel(self) -> None:
        if self.session.cancel():
            self.worker.cancel()
            self._update_controls()
            self.progress_var.set(self.session.progress_text())

    def _poll(self) -> None:
        self._poll_job = None
        if self._closed:
            return
        for msg in self.worker.poll():
            self.handle(msg)
        if self.session.state in (AppState.SOLVING, AppState.CANCELLING):
            self.progress_var.set(self.session.progress_text())
            self._draw_progress()
            self._poll_job = self.frame.after(POLL_MS, self._poll)
        else:
            self._update_controls()

    def handle(self, msg: tuple) -> None:
        """One worker message (tests feed them here)."""
        had_plan = self.doc.plan is not None
        verdict = self.session.handle(msg)
        if verdict is not None and msg[0] == "done":
            for fn in self.result_listeners:
                fn(msg[1])
        if verdict == "accepted" and self._started_at_load != self._loads:
            # Another scenario was opened meanwhile: this plan is not for it.
            self.session.outcome += " It was for the scenario open before, so it is not kept."
        elif verdict == "accepted":
            if self.session.result.get("warm_start"):
                self.session.outcome += " (Warm start from the previous plan.)"
            try:
                self.doc.set_plan(self.session.result, self._sent or self.doc.portable_dict())
            except InputError as e:
                self.session.outcome += f" (cannot replay it: {e})"
        elif verdict == "rejected" and had_plan and "previous" not in self.session.outcome:
            self.session.outcome += " The previous plan is kept."
        if verdict == "rejected" and msg[0] == "done" and self._started_at_load == self._loads:
            self.doc.set_attempt(msg[1], self._sent or self.doc.portable_dict())  # can be viewed, marked
        if verdict is not None:
            self._show_outcome()

    def _show_outcome(self) -> None:
        s = self.session
        # One time per solve: the outcome sentence gives the solver's; the line above
        # says only how many iterations ran.
        n = s.iteration
        self.progress_var.set(f"solve ended after {n} iteration{'s' if n != 1 else ''}" if s.history
                              else "solve ended")
        self.show_message(s.outcome)
        self._draw_progress()
        self._update_controls()

    def _draw_progress(self) -> None:
        """log10(primal infeasibility) against iteration."""
        c = self.plot
        h = self.session.history
        c.delete("all")
        w, ht = max(c.winfo_width(), int(c["width"]) if c.winfo_width() <= 1 else 0), int(c["height"])
        if not h:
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

    def close(self) -> None:
        self._closed = True
        self.live.close()
        if self._poll_job is not None:
            try:
                self.frame.after_cancel(self._poll_job)
            except tk.TclError:
                pass
            self._poll_job = None
