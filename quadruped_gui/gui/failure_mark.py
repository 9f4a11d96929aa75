"""Where a solve failed, marked on the gait grid.

A solve that ends without converging carries ``result["failure"]`` (group, t in s,
knot, leg "LF" … or None, value, unit, hint; see ``results.failure_words``).  The
outcome sentence names it; this marks the time on the grid: a red dashed vertical line
at t over the leg's row when the failure names a leg, else over all four rows, with a
small label.  A cancelled solve did not fail: no mark.  The mark goes at the next solve
that ends, or when another scenario is opened.
"""

from __future__ import annotations

from ..files.results import failure_words
from ..srbd import LEGS
from .document import Document
from ..gait_grid import CELL_HEIGHT, RULER_HEIGHT, GridPanel

MARK_COLOUR = "#d50000"
TAG = "failure-mark"


class FailureMark:
    """Listens to the solve panel's ended solves (``on_result``) and draws on ``grid``."""

    def __init__(self, doc: Document, grid: GridPanel):
        self.doc, self.grid = doc, grid
        self.failure: dict | None = None
        grid.decorations.append(self.draw)
        doc.subscribe(self._changed)

    def _changed(self, changes) -> None:
        if "loaded" in changes:
            self.set_failure(None)

    def on_result(self, result: dict) -> None:
        """A solve ended with ``result`` (the result dict)."""
        failed = result.get("status") not in ("optimal", "acceptable", "cancelled")  # a Cancel is no failure
        failure = result.get("failure") if failed else None
        ok = isinstance(failure, dict) and isinstance(failure.get("t"), (int, float))
        self.set_failure(dict(failure) if ok else None)

    def set_failure(self, failure: dict | None) -> None:
        self.failure = failure
        self.draw()

    @property
    def words(self) -> str:
        return failure_words(self.failure) if self.failure else ""

    def rows(self) -> tuple[int, int]:
        """The rows (first, last, 0-based leg index) the mark spans."""
        leg = (self.failure or {}).get("leg")
        if leg in LEGS:
            i = LEGS.index(leg)
            return i, i
        return 0, len(LEGS) - 1

    def draw(self) -> None:
        c = self.grid.canvas
        c.delete(TAG)
        if self.failure is None:
            return
        t = min(max(float(self.failure["t"]), 0.0), self.doc.timing.total_time)
        x = self.grid.x_of_time(t)
        first, last = self.rows()
        y0, y1 = RULER_HEIGHT + first * CELL_HEIGHT, RULER_HEIGHT + (last + 1) * CELL_HEIGHT
        c.create_line(x, y0, x, y1, fill="#ffffff", width=7, tags=(TAG,))  # stands out from cell borders
        c.create_line(x, y0, x, y1, fill=MARK_COLOUR, width=3, dash=(4, 2), tags=(TAG, f"{TAG}-line"))
        c.create_polygon(x - 5, 0, x + 5, 0, x, 8, fill=MARK_COLOUR, outline="", tags=(TAG,))
        c.create_text(x + 6, 9, text=f"fails here: t = {t:.2f} s", anchor="nw", fill=MARK_COLOUR,
                      font=("TkDefaultFont", 7, "bold"), tags=(TAG,))
        c.tag_raise(TAG)

    def line_coords(self) -> list[float] | None:
        """The mark's line (x0, y0, x1, y1) on the grid canvas, None when there is none."""
        items = self.grid.canvas.find_withtag(f"{TAG}-line")
        return list(self.grid.canvas.coords(items[0])) if items else None
