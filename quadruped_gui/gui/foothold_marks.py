"""Where the plan's feet stand on the terrain, marked on the gait grid.

Each stance run of the plan whose foothold (``sampler.plan_footholds``: where the plan
holds the foot through the run) lies on a terrain feature gets, in the run's first cell,
a small white badge with the feature's number as the Terrain tab lists it (1, 2, …; a
gap's in red: no foot should stand there); the cell's hover readout adds "foothold on 2
box". Drawn for a current plan only (an edited grid or terrain no longer matches the plan
until the next START), again after every rebuild of the grid and at every plan change.
"""

from __future__ import annotations

from ..gait_grid import CELL_HEIGHT, LABEL_WIDTH, RULER_HEIGHT, GridPanel
from ..scene.sampler import plan_footholds
from .background import plan_validated
from .document import Document

TAG = "foothold-mark"
BADGE_FILL = "#ffffff"
BADGE_TEXT = "#263238"
GAP_TEXT = "#d50000"
FONT = ("TkDefaultFont", 7, "bold")


class FootholdMarks:
    """On ``grid``, the terrain features under ``doc``'s plan's footholds."""

    def __init__(self, doc: Document, grid: GridPanel):
        self.doc, self.grid = doc, grid
        grid.decorations.append(self.draw)
        grid.describers.append(self.describe)
        doc.subscribe(self._changed)
        self.draw()

    def _changed(self, changes) -> None:
        if changes & {"plan", "loaded", "terrain", "timing"}:
            self.draw()

    def footholds(self) -> list:
        """The current plan's footholds that stand on a terrain feature (``Foothold``)."""
        plan = self.doc.plan
        if plan is None or not self.doc.plan_current or self.doc.terrain.is_flat:
            return []
        try:
            footholds, _ = plan_footholds(plan_validated(plan))
        except Exception:  # not a full result: nothing to mark
            return []
        return [f for f in footholds if f.feature >= 0]

    def _slot(self, t: float) -> int:
        timing = self.doc.timing
        return min(int(t / timing.gait_period + 1e-9), timing.n_slots - 1)

    def marks(self) -> list[tuple[int, int, str]]:
        """(leg, slot, text) of every badge: the run's first slot, the feature's number."""
        return [(f.leg, self._slot(f.t_down), str(f.feature + 1)) for f in self.footholds()]

    def draw(self) -> None:
        c = self.grid.canvas
        c.delete(TAG)
        w = self.grid.cell_width
        for f in self.footholds():
            x0 = LABEL_WIDTH + self._slot(f.t_down) * w
            y0 = RULER_HEIGHT + f.leg * CELL_HEIGHT
            text = c.create_text(x0 + 3, y0 + 3, text=str(f.feature + 1), anchor="nw", font=FONT,
                                 fill=GAP_TEXT if f.kind == "gap" else BADGE_TEXT, tags=(TAG, f"{TAG}-text"))
            a, b, cc, d = c.bbox(text)
            badge = c.create_rectangle(a - 1, b, cc, d - 1, fill=BADGE_FILL, outline="", tags=(TAG,))
            c.tag_lower(badge, text)
        c.tag_raise(TAG)

    def describe(self, leg: int, slot: int) -> str:
        """The hover readout's words for a cell in a run whose foothold is on a feature."""
        for f in self.footholds():
            if f.leg == leg and self._slot(f.t_down) <= slot <= self._slot(f.t_up):
                return f"foothold on {f.feature + 1} {f.kind}"
        return ""
