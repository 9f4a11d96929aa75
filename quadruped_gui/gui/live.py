"""Live mode: with the "live" toggle on, a pose edit (a committed initial/final position
or orientation field, a goal drag in the 3D view, an undo of one) re-solves by itself.

The solve starts ``DEBOUNCE_MS`` after the last such edit (a run of quick edits makes
one solve, for the last of them), warm from the latest plan (the solve panel's START
does that unless "cold" is ticked). A solve still running for an older edit is
cancelled at once; the new one starts when the worker has stopped. A plan that
arrives for an older edit is kept only as out of date (the document compares its
scenario with the edited one), so the replay shows a plan as current only when it is
for the scenario on screen.
"""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk

from .logic import AppState
from .document import solve_key
from .widgets import Tooltip

DEBOUNCE_MS = 400  # quiet time after the last pose edit before the solve starts
RETRY_MS = 60  # while a cancelled solve winds down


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
        Tooltip(self.button, "Re-solve by itself, warm, about half a second after each edit of a pose "
                             "(the pose fields, or dragging the goal marker in the 3D view)")
        self._job = None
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
        elif "poses" in changes and self.on:
            self.schedule()

    def _running_is_stale(self) -> bool:
        sent = self.panel.sent
        return sent is None or solve_key(sent) != self.doc.key()

    def schedule(self) -> None:
        """(Re)start the quiet-time timer; cancel a solve running for an older edit."""
        self._cancel_timer()
        if self.panel.state is AppState.SOLVING and self._running_is_stale():
            self.panel.cancel()
        self._job = self.panel.frame.after(DEBOUNCE_MS, self._fire)

    def _fire(self) -> None:
        self._job = None
        if self._closed or not self.on:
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
