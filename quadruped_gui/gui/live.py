"""Live mode: with the "live" toggle on, every edit that changes the plan (a pose field,
a goal drag in the 3D view, a grid cell or paint stroke, the timing, a model field, a terrain edit, a
solver setting, an undo of one) re-solves by itself.

The solve starts ``DEBOUNCE_MS`` after the edit's commit (a run of quick edits makes
one solve, for the last of them); during a drag (a goal drag or a paint stroke, an
open merge in the document) it waits for the release, or for ``DRAG_QUIET_S`` without
a change. It solves warm from the latest plan (the solve panel's START does that
unless "cold" is ticked); the replay keeps playing that plan, greyed, meanwhile. A solve still running for an older edit is
cancelled at once; the new one starts when the worker has stopped. A plan that
arrives for an older edit is kept only as out of date (the document compares its
scenario with the edited one), so the replay shows a plan as current only when it is
for the scenario on screen.
"""

from __future__ import annotations

import time
import tkinter as tk
from tkinter import ttk

from .logic import AppState
from .document import solve_key
from .widgets import Tooltip

DEBOUNCE_MS = 50  # from an edit's commit to the solve's start (Return, a release and a click commit)
DRAG_POLL_MS = 30  # during a drag: how often to look for its release
DRAG_QUIET_S = 1.0  # a drag held still this long is solved where it is
RETRY_MS = 30  # while a cancelled solve winds down
PLAN_ASPECTS = frozenset({"poses", "grid", "timing", "model", "settings", "terrain"})  # edits a plan depends on


class LiveMode:
    """The "live" toggle in ``row`` (the solve panel's button row) and its timer.

    ``panel`` is the ``SolvePanel``: its ``doc``, ``state``, ``start()``, ``cancel()``,
    ``solving_key()``. ``starts`` counts the solves live mode started (tests read it)."""

    def __init__(self, panel, row):
        self.panel = panel
        self.doc = panel.doc
        self.var = tk.BooleanVar(value=False)
        self.button = ttk.Checkbutton(row, text="live", variable=self.var, command=self.toggled)
        self.button.pack(side="left", padx=(0, 6))
        Tooltip(self.button, "Re-solve by itself, warm, after each edit that changes the plan (a pose, "
                             "the goal dragged in the 3D view, a grid cell, the timing, the robot, a solver "
                             "setting); the replay plays the previous plan, greyed, meanwhile")
        self._job = None
        self._last_edit = 0.0
        self._closed = False
        self.starts = 0
        self.doc.subscribe(self._changed)

    @property
    def on(self) -> bool:
        return bool(self.var.get())

    def set(self, on: bool) -> None:
        self.var.set(bool(on))
        self.toggled()

    def toggled(self) -> None:
        if self.on and self.doc.plan is not None and not self.doc.plan_current:
            self.schedule()
        elif not self.on:
            self._cancel_timer()

    def _changed(self, changes) -> None:
        if "loaded" in changes:
            self._cancel_timer()
        elif PLAN_ASPECTS & changes and self.on:
            self.schedule()

    def _running_is_stale(self) -> bool:
        sent = self.panel.sent
        return sent is None or solve_key(sent) != self.doc.key()

    def schedule(self) -> None:
        """(Re)start the quiet-time timer; cancel a solve running for an older edit."""
        self._cancel_timer()
        self._last_edit = time.monotonic()
        if self.panel.state is AppState.SOLVING and self._running_is_stale():
            self.panel.cancel()
        self._job = self.panel.frame.after(DEBOUNCE_MS, self._fire)

    def _fire(self) -> None:
        self._job = None
        if self._closed or not self.on:
            return
        if self.doc.merging and time.monotonic() - self._last_edit < DRAG_QUIET_S:
            self._job = self.panel.frame.after(DRAG_POLL_MS, self._fire)  # a drag: solve at its release
            return
        state = self.panel.state
        if state in (AppState.SOLVING, AppState.CANCELLING):
            if state is AppState.SOLVING and not self._running_is_stale():
                return  # already solving the scenario on screen
            if state is AppState.SOLVING:
                self.panel.cancel()
            self._job = self.panel.frame.after(RETRY_MS, self._fire)
            return
        if self.doc.plan_current:
            return
        if self.panel.start():
            self.starts += 1

    def _cancel_timer(self) -> None:
        if self._job is not None:
            try:
                self.panel.frame.after_cancel(self._job)
            except tk.TclError:
                pass
            self._job = None

    @property
    def pending(self) -> bool:
        """True while a re-solve waits for its quiet time."""
        return self._job is not None

    def close(self) -> None:
        self._closed = True
        self._cancel_timer()
