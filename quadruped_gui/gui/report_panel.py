"""The solve report panel: ``report.solve_report``'s lines for the plan shown (after a
solve, or on opening a result), the same numbers ``quadruped-gui check`` prints.

It shows the plan's report, or, when the last solve ended without converging but with
a motion (``doc.attempt``), that attempt's, with a button that makes it the plan so it
can be replayed and inspected (marked as not converged everywhere). The check
(every constraint re-evaluated, RK4 per step) runs in a background thread.
"""

from __future__ import annotations

import logging
import tkinter as tk
import tkinter.font as tkfont
from tkinter import ttk

from ..outputs.report import NOT_CONVERGED_MARK, solve_report
from .background import Background, plan_check, plan_validated
from .document import Document
from .widgets import ERROR_COLOUR, STALE_COLOUR, Tooltip

log = logging.getLogger(__name__)

EMPTY_TEXT = "The report of a solve (or of an opened result) shows here."


FONT_SIZES = (8, 7, 6)  # points of the report's text, largest first: the first at which it fits


class ReportPanel:
    """In ``self.frame``: a read-only text of the report (``text()``), the line over it
    (``title_var``), and "view it anyway" for a solve that did not converge."""

    def __init__(self, parent, doc: Document, width_chars: int = 60, height_lines: int = 11,
                 title: str | None = "Solve report"):
        self.doc = doc
        # Untitled in a tab that names it already.
        self.frame = (ttk.LabelFrame(parent, text=title, padding=(6, 2, 6, 4)) if title else
                      ttk.Frame(parent, padding=(2, 0, 2, 0)))
        self.report = None  # the SolveReport shown
        self.shown = None  # the Plan (plan or attempt) it is for
        self.bg = Background(self.frame)
        head = ttk.Frame(self.frame)
        head.pack(fill="x")
        self.title_var = tk.StringVar(value="")
        self.title_label = ttk.Label(head, textvariable=self.title_var, foreground=STALE_COLOUR)
        self.title_label.pack(side="left", fill="x", expand=True)
        head.bind("<Configure>", lambda e: self.title_label.configure(wraplength=max(e.width - 130, 120)))
        self.view_button = ttk.Button(head, text="view it anyway", style="Small.TButton", command=self.view_attempt)
        Tooltip(self.view_button, "Replay the motion of the solve that did not converge (marked as such)")
        body = ttk.Frame(self.frame)
        body.pack(fill="both", expand=True)
        # A real monospace family (a ("TkFixedFont", 9) tuple would name no family), so
        # check's table keeps its columns.
        mono = tkfont.nametofont("TkFixedFont").copy()
        mono.configure(size=FONT_SIZES[0])  # check's rows (about 75 characters) fit the side panel unwrapped
        bold = mono.copy()
        bold.configure(weight="bold")
        self._fonts = (mono, bold)
        self.text_widget = tk.Text(body, width=width_chars, height=height_lines, wrap="word",
                                   font=mono, relief="flat", background="#fbfbfb", borderwidth=0, pady=1,
                                   highlightthickness=1, highlightbackground="#cfd8dc")
        scroll = ttk.Scrollbar(body, orient="vertical", command=self.text_widget.yview)
        self.text_widget.configure(yscrollcommand=scroll.set)
        self.text_widget.pack(side="left", fill="both", expand=True)
        scroll.pack(side="right", fill="y")
        self.text_widget.tag_configure("mark", foreground=ERROR_COLOUR, font=bold)
        self.text_widget.tag_configure("bad", foreground=ERROR_COLOUR)
        self.text_widget.tag_configure("dim", foreground="#607080")
        self._set_text([(EMPTY_TEXT, "dim")])
        self._fit_width = None
        self.text_widget.bind("<Configure>", self._resized, add="+")
        doc.subscribe(self._changed)
        self._changed(frozenset({"plan", "attempt"}))

    # The document ----------------------------------------------------------------------
    def _changed(self, changes) -> None:
        if not {"plan", "attempt", "loaded"} & changes:
            return
        doc = self.doc
        target = doc.attempt if doc.attempt is not None else doc.plan
        if target is not self.shown:
            self.shown = target
            self.report = None
            self._show_pending()
        self._update_title()

    def _show_pending(self) -> None:
        plan = self.shown
        if plan is None:
            self._set_text([(EMPTY_TEXT, "dim")])
            return
        try:
            plan_validated(plan)
        except Exception as e:
            self._set_text([(f"No report for this plan: {e}", "dim")])
            return
        if "check" in plan.extra:
            self._report_done(plan, plan.extra["check"])
            return
        self._set_text([("checking the plan (every constraint, and RK4 over every step)…", "dim")])
        self.bg.run(lambda p=plan: plan_check(p), lambda rep, p=plan: self._report_done(p, rep),
                    lambda e, p=plan: self._report_failed(p, e))

    def _report_done(self, plan, check) -> None:
        if plan is not self.shown:
            return
        try:
            rep = solve_report(plan_validated(plan), check=check)
        except Exception as e:
            self._report_failed(plan, e)
            return
        self.report = rep
        lines = []
        for line in rep.lines():
            tag = ""
            if line.startswith(NOT_CONVERGED_MARK) or line.startswith("IPOPT "):
                tag = "mark"
            elif ("VIOLATED" in line or line.startswith(("FAIL", "robot limits: FAIL", "unreachable:"))
                  or line.endswith(" OVER")):
                tag = "bad"
            lines.append((line, tag))
        self._set_text(lines)
        self._update_title()

    def _report_failed(self, plan, error) -> None:
        if plan is self.shown:
            log.error("the solve report failed: %s", error)
            self._set_text([(f"No report for this plan: {error}", "bad")])

    def _update_title(self) -> None:
        doc, plan = self.doc, self.shown
        colour = STALE_COLOUR
        if plan is None:
            text = ""
        elif plan is doc.attempt:
            text = f"{NOT_CONVERGED_MARK}: the last solve's motion (the plan shown is the previous one)"
            colour = ERROR_COLOUR
        else:
            name = plan.result.get("name", "")
            src = "solved" if plan.source == "solve" else "viewed, not converged" if plan.source == "attempt" \
                else "opened from a file"
            text = f"{name}: {src}" + ("" if doc.plan_current else " · out of date (for the previous edits)")
            if plan.result.get("status") not in ("optimal", "acceptable"):
                colour = ERROR_COLOUR
        self.title_var.set(text)
        self.title_label.configure(foreground=colour)
        if doc.attempt is not None and plan is doc.attempt:
            self.view_button.pack(side="right", before=self.title_label)  # never squeezed out by a long title
        else:
            self.view_button.pack_forget()

    def view_attempt(self) -> None:
        self.doc.view_attempt()

    # Text ------------------------------------------------------------------------------
    def _set_text(self, lines) -> None:
        t = self.text_widget
        t.configure(state="normal")
        t.delete("1.0", "end")
        for i, (line, tag) in enumerate(lines):
            t.insert("end", line + ("\n" if i < len(lines) - 1 else ""), tag or ())
        t.configure(state="disabled")
        self.fit()

    def _resized(self, event) -> None:
        if (event.width, event.height) != self._fit_width:
            self._fit_width = (event.width, event.height)
            self.fit()

    def fit(self) -> None:
        """The largest of ``FONT_SIZES`` at which the whole report shows without
        scrolling (a narrow side panel, as at 1024 px, wraps its rows), else the smallest."""
        t = self.text_widget
        if t.winfo_height() <= 1:
            return
        for size in FONT_SIZES:
            for font in self._fonts:
                font.configure(size=size)
            t.update_idletasks()
            if t.yview() == (0.0, 1.0):
                break

    def text(self) -> str:
        return self.text_widget.get("1.0", "end-1c")

    def close(self) -> None:
        self.bg.close()
