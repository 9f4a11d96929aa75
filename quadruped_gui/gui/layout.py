"""The window's pane sizes: the default split (the 3D view keeps ``MIN_CANVAS`` px, the
timeline's two default strips get ``GOOD_STRIP`` px each when the screen allows, never
less than ``timeline_panel.MIN_STRIP``), remembered across runs in the configuration
folder (``layout.json``, with the window size they were set in: they apply to a window of
about that size only), and View › Reset layout.

    ┌ menus ────────────────────────────────────────────────┬───────────────────────────┐
    │ 3D view: toolbar rows, canvas, hint                    │ START · progress · outcome│
    │ ── sash ──                                             │ Motion│Robot│Solver│Report│
    │ tabs: Gait grid │ Timeline                             │ (the tab chosen)          │
    │ replay bar                                             │                           │
    └────────────────────────────────────────────────────────┴───────────────────────────┘
"""

from __future__ import annotations

import json
import logging

from ..files.scenario import write_json_atomic
from ..outputs.timeline import figure_height_for
from .recent import config_dir
from .timeline_panel import MIN_STRIP, WINDOW_STRIPS
from .widgets import scale_factor

log = logging.getLogger(__name__)

SIDE_WIDTH = 480  # px of the side panel at first
MIN_CANVAS = 250  # px of 3D canvas kept when the screen allows
GOOD_STRIP = 80  # px per default strip when the screen allows
BIG_STRIP = 120  # px per default strip at most at first (a large screen)
SAME_WINDOW = 0.03  # remembered pane sizes apply to a window within 3 % of the one they were set in
FORMAT = "quadruped-gui/layout@1"


class Layout:
    """The split of ``app``'s panes: set once the window has its size, saved on close."""

    def __init__(self, app):
        self.app = app
        self.path = config_dir() / "layout.json"
        self.done = False

    # Sizes -----------------------------------------------------------------------------
    def lower_height(self, strip_px: float) -> int:
        """The lower tabs' height (px) that gives each default strip ``strip_px``."""
        tp, lower = self.app.timeline_panel, self.app.lower
        pages = [lower.nametowidget(p) for p in lower.tabs()]
        tabs = max(lower.winfo_reqheight() - max(p.winfo_reqheight() for p in pages), 24)  # the tab row
        return tabs + tp.chrome_height() + figure_height_for(WINDOW_STRIPS, strip_px)

    def view_chrome(self) -> int:
        """The 3D view's height other than its canvas (the toolbar rows and the hint)."""
        v = self.app.view
        return max(v.frame.winfo_reqheight() - v.canvas3d.canvas.winfo_reqheight(), 0)

    def default_side(self) -> int:
        """The side panel's width: ``SIDE_WIDTH``, less on a narrow window. With Tk's
        scaling above the standard (larger text) it grows to what its tabs ask for, up
        to half the window."""
        app = self.app
        w = app.upper.winfo_width()
        side = min(SIDE_WIDTH, 0.36 * w)
        if scale_factor(app.root) > 1.0:
            need = max([sf.inner.winfo_reqwidth() + sf.scroll.winfo_reqwidth() + 8
                        for sf in app.side_scrolls.values()] + [app.solve_panel.frame.winfo_reqwidth() + 8])
            side = min(max(side, need), 0.5 * w)
        return int(side)

    def default_lower(self, column_h: int) -> int:
        """The lower pane's height in a view column ``column_h`` px tall."""
        least = max(self.lower_height(MIN_STRIP) + 8, self.app.grid_panel.frame.winfo_reqheight() + 30)
        good = self.lower_height(GOOD_STRIP)
        spare = column_h - self.view_chrome() - MIN_CANVAS
        if spare >= good:
            return max(good, min(spare, self.lower_height(BIG_STRIP)))
        return max(least, spare)

    # Applying --------------------------------------------------------------------------
    before_whole: dict | None = None  # the panes' sizes while a view has the whole window

    def first_split(self, event=None) -> None:
        """Once the view column has its height: the remembered split, else the default."""
        col = self.app.view_column
        h = col.winfo_height()
        if self.done or h < 200:
            return
        self.done = True
        saved = self.load()
        self.apply(saved)

    def apply(self, saved: dict | None = None) -> None:
        app = self.app
        app.root.update_idletasks()
        col = app.view_column
        h = col.winfo_height()
        lower = self.default_lower(h)
        side = self.default_side()
        if saved and self.same_window(saved.get("window"), (app.upper.winfo_width(), h)):
            lower = saved.get("lower", lower)
            side = saved.get("side", side)
        if saved:
            tab = saved.get("lower_tab")
            if tab in ("Gait grid", "Timeline"):
                app.lower.select(0 if tab == "Gait grid" else 1)
        lower = int(min(max(lower, 60), h - 120))
        col.sashpos(0, h - lower)
        w = app.upper.winfo_width()
        side = int(min(max(side, 300), w - 400))
        app.upper.sashpos(0, w - side)

    @staticmethod
    def same_window(saved, now) -> bool:
        """Sizes remembered in a window of ``saved`` (width, view column height) px apply
        to one of ``now`` only when it is about as large: a side panel remembered on a
        large screen would squeeze a small one's 3D view and replay bar."""
        if not (isinstance(saved, (list, tuple)) and len(saved) == 2):
            return False
        return all(abs(a - b) <= SAME_WINDOW * b for a, b in zip(saved, now))

    def reset(self) -> None:
        """View › Reset layout: the default split, and nothing remembered."""
        try:
            self.path.unlink()
        except OSError:
            pass
        app = self.app
        app.lower.select(0)
        self.apply(None)

    # Remembering -----------------------------------------------------------------------
    def current(self) -> dict:
        app = self.app
        col = app.view_column
        return {"format": FORMAT, "window": [app.upper.winfo_width(), col.winfo_height()],
                "lower": col.winfo_height() - col.sashpos(0),
                "side": app.upper.winfo_width() - app.upper.sashpos(0),
                "lower_tab": app.lower.tab(app.lower.select(), "text")}

    def load(self) -> dict | None:
        try:
            d = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            return None
        out = {k: d[k] for k in ("lower", "side") if isinstance(d.get(k), int) and d[k] > 0}
        if isinstance(d.get("lower_tab"), str):
            out["lower_tab"] = d["lower_tab"]
        w = d.get("window")
        if isinstance(w, list) and len(w) == 2 and all(isinstance(v, int) and v > 0 for v in w):
            out["window"] = w
        return out

    def save(self) -> None:
        if not self.done:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # a view in the whole window: remember the panes as they were before it
            write_json_atomic(self.path, self.before_whole or self.current())
        except (OSError, ValueError) as e:  # a read-only home must not stop the window
            log.warning("cannot remember the layout in %s: %s", self.path, e)
