"""Tools › Suggest gaits: the gait search (``gait_search.suggest``) in the background,
and a small dialog that offers the best few gaits to apply to the grid.

The search runs in a thread of the window's process; its solves run in child processes
(``batch.LocalPool``), so the thread only waits and the window stays responsive.  The
thread never touches Tk: it posts ``("progress", solved, budget, best score)``,
``("done", [Ranked …], stopped)`` or ``("error", text)`` on a queue that the dialog
drains in an ``after()`` loop.  **Cancel** asks the search to stop (its running solves
are ended) and the dialog then offers what was solved so far.

Applying a suggestion replaces the grid and the timing (its gait period) in ONE
undoable edit (``apply_gait``), labelled "suggested gait".
"""

from __future__ import annotations

import logging
import queue
import threading
import tkinter as tk
from dataclasses import replace
from tkinter import font as tkfont, ttk
from typing import Callable

from ..errors import InputError
from ..schedule.reach import refuse_unreachable_poses
from ..files.scenario import Scenario
from .document import Document, _frozen
from .widgets import ERROR_COLOUR, INFO_COLOUR

log = logging.getLogger(__name__)

POLL_MS = 100
DEFAULT_BUDGET = 24
DEFAULT_SHOWN = 5
HEADING_PAD = 20  # px around a column header's text (the theme's padding and a margin)


def apply_gait(doc: Document, scenario: Scenario, label: str = "suggested gait") -> bool:
    """Put ``scenario``'s gait grid and timing into the document as one undoable edit."""
    state = replace(doc._state, timing=scenario.timing, cells=_frozen(scenario.grid.cells), memory=None)
    return doc._edit(label, state)


def gait_words(ranked) -> str:
    """The presets per cycle, runs of one preset joined (``trot ×3, walk``)."""
    if ranked.presets is None:
        return "the grid as it is"
    out, prev, n = [], None, 0
    for p in list(ranked.presets) + [None]:
        if p == prev:
            n += 1
            continue
        if prev is not None:
            out.append(prev if n == 1 else f"{prev} ×{n}")
        prev, n = p, 1
    return ", ".join(out)


class SuggestDialog:
    """The dialog (``self.top``); ``search_fn(scenario, n=, budget=, progress=,
    should_stop=) -> [Ranked]`` (default ``gait_search.suggest``; tests inject one)."""

    def __init__(self, root, doc: Document, search_fn: Callable | None = None,
                 budget: int = DEFAULT_BUDGET, shown: int = DEFAULT_SHOWN,
                 before_start: Callable[[], bool] = lambda: True):
        self.root, self.doc = root, doc
        if search_fn is None:
            from ..studies.gait_search import suggest as search_fn
        self.search_fn = search_fn
        self.budget, self.shown = budget, shown
        self.before_start = before_start
        self.suggestions: list = []
        self.running = False
        self.stopped = False
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._job = None
        self._searched_key = None

        self.top = top = tk.Toplevel(root)
        top.title("Suggest gaits — quadruped-gui")
        top.transient(root)
        top.protocol("WM_DELETE_WINDOW", self.close)
        f = ttk.Frame(top, padding=8)
        f.pack(fill="both", expand=True)
        ttk.Label(f, text="Searches the move type of every cycle and the gait period for the converged "
                          "plan with the lowest objective (cross-entropy search; each candidate is a solve).",
                  wraplength=520, justify="left", foreground=INFO_COLOUR).grid(row=0, column=0, columnspan=4,
                                                                               sticky="w")
        ttk.Label(f, text="budget (solves)").grid(row=1, column=0, sticky="w", pady=(6, 0))
        self.budget_var = tk.StringVar(value=str(budget))
        self.budget_box = ttk.Spinbox(f, from_=1, to=1000, width=6, textvariable=self.budget_var)
        self.budget_box.grid(row=1, column=1, sticky="w", pady=(6, 0))
        self.search_button = ttk.Button(f, text="Search", command=self.start)
        self.search_button.grid(row=1, column=2, sticky="w", padx=6, pady=(6, 0))
        self.cancel_button = ttk.Button(f, text="Cancel", command=self.cancel)
        self.cancel_button.grid(row=1, column=3, sticky="w", pady=(6, 0))
        ttk.Style(top).configure("Search.Horizontal.TProgressbar", background="#1565c0")
        self.progress = ttk.Progressbar(f, mode="determinate", length=520, maximum=budget,
                                        style="Search.Horizontal.TProgressbar")
        self.progress.grid(row=2, column=0, columnspan=4, sticky="we", pady=(6, 0))
        self.status_var = tk.StringVar(value="")
        self.status = ttk.Label(f, textvariable=self.status_var, wraplength=520, justify="left")
        self.status.grid(row=3, column=0, columnspan=4, sticky="w")
        cols = ("rank", "gait", "period", "score", "iterations")
        self.table = ttk.Treeview(f, columns=cols, show="headings", height=shown, selectmode="browse")
        heading_font = tkfont.nametofont("TkHeadingFont")
        for col, head, width in zip(cols, ("#", "move type per cycle", "gait T (s)", "objective", "iterations"),
                                    (30, 250, 80, 90, 80), strict=True):
            self.table.heading(col, text=head)
            width = max(width, heading_font.measure(head) + HEADING_PAD)  # the header never cut
            self.table.column(col, width=width, minwidth=width, anchor="w" if col == "gait" else "e",
                              stretch=col == "gait")
        self.table.grid(row=4, column=0, columnspan=4, sticky="nsew", pady=(6, 0))
        self.table.bind("<Double-1>", lambda e: self.apply_selected())
        self.table.bind("<<TreeviewSelect>>", lambda e: self._update_buttons())
        buttons = ttk.Frame(f)
        buttons.grid(row=5, column=0, columnspan=4, sticky="e", pady=(6, 0))
        self.apply_button = ttk.Button(buttons, text="Apply to the grid", command=self.apply_selected)
        self.apply_button.pack(side="left", padx=(0, 6))
        ttk.Button(buttons, text="Close", command=self.close).pack(side="left")
        f.columnconfigure(0, weight=1)
        f.rowconfigure(4, weight=1)
        self._update_buttons()

    # The search ------------------------------------------------------------------------
    def start(self) -> bool:
        if self.running:
            return False
        try:
            budget = int(self.budget_var.get())
            if budget < 1:
                raise ValueError
        except ValueError:
            self._say(f"budget: expected a whole number ≥ 1, got {self.budget_var.get()!r}", error=True)
            return False
        if not self.before_start():
            self._say("A field holds a value that was refused; fix it before searching.", error=True)
            return False
        self.budget = budget
        scenario = self.doc.scenario()
        try:
            refuse_unreachable_poses(scenario)  # no gait can help a start or goal the legs cannot stand in
        except InputError as e:
            self._say(f"Cannot search: {e}", error=True)
            return False
        self._searched_key = self.doc.key()
        self.suggestions = []
        self._fill_table()
        self._stop.clear()
        self.stopped = False
        self.running = True
        self.progress.configure(maximum=budget, value=0)
        self._say(f"searching: 0 of {budget} solves…")
        self._thread = threading.Thread(target=self._run, args=(scenario, budget), daemon=True,
                                        name="gait-search")
        self._thread.start()
        self._update_buttons()
        self._job = self.top.after(POLL_MS, self._poll)
        return True

    def _run(self, scenario: Scenario, budget: int) -> None:
        """The background thread: never touches Tk."""
        def progress(done, total, best):
            self._queue.put(("progress", int(done), int(total), None if best is None else best.score))

        try:
            found = self.search_fn(scenario, n=self.shown, budget=budget, progress=progress,
                                   should_stop=self._stop.is_set)
            self._queue.put(("done", list(found), self._stop.is_set()))
        except InputError as e:
            self._queue.put(("error", str(e)))
        except Exception as e:  # a broken search must not leave the dialog hanging
            log.exception("gait search failed")
            self._queue.put(("error", f"the search failed: {e}"))

    def _poll(self) -> None:
        self._job = None
        while True:
            try:
                msg = self._queue.get_nowait()
            except queue.Empty:
                break
            self.handle(msg)
        if self.running:
            self._job = self.top.after(POLL_MS, self._poll)

    def handle(self, msg: tuple) -> None:
        kind = msg[0]
        if kind == "progress":
            _, done, total, best = msg
            self.progress.configure(maximum=total, value=done)
            best_txt = f" · best objective so far {best:.5g}" if best is not None else ""
            what = "stopping" if self._stop.is_set() else "searching"
            self._say(f"{what}: {done} of {total} solves{best_txt}")
        elif kind == "done":
            _, found, stopped = msg
            self.running, self.stopped = False, bool(stopped)
            self.suggestions = found[: self.shown]
            if not stopped:
                self.progress.configure(value=self.progress["maximum"])
            self._fill_table()
            head = "Cancelled; the best of the gaits solved so far" if stopped else "The best gaits found"
            if not found:
                self._say(("Cancelled: " if stopped else "") + "no candidate converged.", error=not stopped)
            else:
                self._say(f"{head}: select one and apply it (one undoable edit).")
        elif kind == "error":
            self.running = False
            self._say(msg[1], error=True)
        self._update_buttons()

    def cancel(self) -> None:
        if self.running:
            self._stop.set()
            self._say("stopping: the running solves are being ended…")

    # The suggestions -------------------------------------------------------------------
    def _fill_table(self) -> None:
        self.table.delete(*self.table.get_children())
        for i, r in enumerate(self.suggestions):
            its = r.summary.get("iterations", "") if isinstance(r.summary, dict) else ""
            score = f"{r.score:.5g}" if r.score is not None else "—"
            self.table.insert("", "end", iid=str(i), values=(i + 1, gait_words(r), f"{r.gait_period:g}",
                                                            score, its))
        if self.suggestions:
            self.table.selection_set("0")

    def selected(self) -> int | None:
        sel = self.table.selection()
        return int(sel[0]) if sel else None

    def apply_selected(self) -> bool:
        i = self.selected()
        if i is None or i >= len(self.suggestions):
            return False
        r = self.suggestions[i]
        changed = apply_gait(self.doc, r.scenario)
        edited = self._searched_key is not None and self._searched_key.get("model") != self.doc.key().get("model")
        note = " (the scenario's model was edited since the search)" if edited else ""
        self._say(f"Applied {gait_words(r)} at gait T {r.gait_period:g} s{note}; Edit › Undo takes it back."
                  if changed else "The grid already holds this gait.")
        return changed

    def _update_buttons(self) -> None:
        self.search_button.state(["disabled"] if self.running else ["!disabled"])
        self.cancel_button.state(["!disabled"] if self.running else ["disabled"])
        can_apply = not self.running and self.selected() is not None
        self.apply_button.state(["!disabled"] if can_apply else ["disabled"])

    def _say(self, text: str, error: bool = False) -> None:
        self.status_var.set(text)
        self.status.configure(foreground=ERROR_COLOUR if error else "#263238")

    def close(self) -> None:
        """Stop the search (if running) and close the dialog."""
        self._stop.set()
        if self._job is not None:
            try:
                self.top.after_cancel(self._job)
            except tk.TclError:
                pass
            self._job = None
        self.running = False
        try:
            self.top.destroy()
        except tk.TclError:
            pass

    def wait(self, timeout: float = 60.0) -> bool:
        """Tests: wait for the thread to end (True when it did)."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True
