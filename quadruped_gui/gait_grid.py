"""The gait-grid editor: a view of a ``gait.GaitGrid`` (4 legs × slots) with its controls.

Mouse (X11 buttons; on macOS the right button is Button-2 and the middle one Button-3):

* left click toggles a cell;
* right button held paints every cell the pointer crosses (the segment between two
  motion events is sampled, so fast drags leave no gaps);
* middle click switches painting between contact and swing (shown under the grid).

Colours (SPEC §5): contact red, yellow, brown, purple for LF, LH, RF, RH; swing blue,
``#000077`` and ``#0000ff`` on alternating cycles.
"""

from __future__ import annotations

import logging
import math
import tkinter as tk
from tkinter import messagebox, ttk
from typing import Callable

from .gait import PRESETS, GaitGrid, Timing
from .srbd import LEGS

log = logging.getLogger(__name__)

CONTACT_COLOURS = ("#ff0000", "#ffd700", "#a0522d", "#9932cc")  # LF LH RF RH
SWING_COLOURS = ("#000077", "#0000ff")  # alternate per cycle
LABEL_WIDTH = 34
HEADER_HEIGHT = 18
CELL_HEIGHT = 26
MIN_CELL_WIDTH = 7
MAX_CELL_WIDTH = 48


def cell_colour(leg: int, cycle: int, contact: bool) -> str:
    """Fill colour of a cell of leg ``leg`` (0..3) in cycle ``cycle`` (0-based)."""
    return CONTACT_COLOURS[leg] if contact else SWING_COLOURS[cycle % 2]


def split_cycle(cycle: int) -> tuple[int, int]:
    """Cycle number (1-based) → (tens, units)."""
    return divmod(int(cycle), 10)


def join_cycle(tens, units, n_cycles: int) -> int:
    """(tens, units) → cycle number clamped to 1 … ``n_cycles``."""
    try:
        value = int(tens) * 10 + int(units)
    except (TypeError, ValueError):
        value = 1
    return max(1, min(n_cycles, value))


def cells_on_segment(x0: float, y0: float, x1: float, y1: float,
                     locate: Callable[[float, float], tuple | None], step: float) -> list[tuple]:
    """Distinct cells (in order) under the segment (x0, y0)–(x1, y1), sampled every
    ``step`` px; ``locate(x, y)`` gives a cell or None."""
    n = max(1, int(math.ceil(math.hypot(x1 - x0, y1 - y0) / max(step, 1e-6))))
    out: list[tuple] = []
    for i in range(n + 1):
        t = i / n
        cell = locate(x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        if cell is not None and (not out or out[-1] != cell) and cell not in out:
            out.append(cell)
    return out


class GaitGridEditor:
    """The grid canvas plus its controls, in ``self.frame``.

    ``grid`` is the model; every edit calls ``on_change()``. ``confirm(title, text)``
    asks the user (a message box; tests replace it).
    """

    def __init__(self, parent, grid: GaitGrid, on_change: Callable[[], None] | None = None):
        self.frame = ttk.Frame(parent)
        self.grid = grid
        self.on_change = on_change or (lambda: None)
        self.confirm = lambda title, text: messagebox.askyesno(title, text, parent=self.frame)
        self.paint_contact = True
        self._last_paint = None
        self._cell_items: dict[tuple, int] = {}
        self._cell_fill: dict[tuple, str] = {}
        self._cell_w = 20.0

        self.info_var = tk.StringVar()
        ttk.Label(self.frame, textvariable=self.info_var).grid(row=0, column=0, columnspan=2, sticky="w")
        self.canvas = tk.Canvas(self.frame, height=HEADER_HEIGHT + 4 * CELL_HEIGHT + 2,
                                width=600, background="#ffffff", highlightthickness=0)
        self.canvas.grid(row=1, column=0, columnspan=2, sticky="ew")
        self.xscroll = ttk.Scrollbar(self.frame, orient="horizontal", command=self.canvas.xview)
        self.canvas.configure(xscrollcommand=self.xscroll.set)
        self.xscroll.grid(row=2, column=0, columnspan=2, sticky="ew")
        self.mode_var = tk.StringVar()
        self.mode_label = ttk.Label(self.frame, textvariable=self.mode_var)
        self.mode_label.grid(row=3, column=0, columnspan=2, sticky="w")

        controls = ttk.Frame(self.frame)
        controls.grid(row=4, column=0, columnspan=2, sticky="w", pady=(4, 0))
        ttk.Label(controls, text="cycle").grid(row=0, column=0, padx=(0, 3))
        self.tens_var = tk.StringVar(value="0")
        self.units_var = tk.StringVar(value="1")
        self.tens = ttk.Spinbox(controls, from_=0, to=0, width=3, textvariable=self.tens_var,
                                command=self._cycle_changed, state="readonly", wrap=False)
        self.units = ttk.Spinbox(controls, from_=0, to=9, width=3, textvariable=self.units_var,
                                 command=self._cycle_changed, state="readonly", wrap=False)
        ttk.Label(controls, text="tens").grid(row=0, column=2, padx=(1, 4))
        self.tens.grid(row=0, column=1)
        self.units.grid(row=0, column=3)
        ttk.Label(controls, text="units").grid(row=0, column=4, padx=(1, 4))
        self.cycle_var = tk.StringVar()
        ttk.Label(controls, textvariable=self.cycle_var, width=14).grid(row=0, column=5, padx=(0, 8))
        ttk.Label(controls, text="move type").grid(row=0, column=6, padx=(0, 3))
        self.move_var = tk.StringVar(value="trot")
        self.move = ttk.Combobox(controls, values=PRESETS, textvariable=self.move_var, width=7,
                                 state="readonly")
        self.move.grid(row=0, column=7, padx=(0, 8))
        buttons = ttk.Frame(self.frame)
        buttons.grid(row=5, column=0, columnspan=2, sticky="w", pady=(4, 0))
        self.apply_cycle_button = ttk.Button(buttons, text="apply to cycle", command=self.apply_to_cycle)
        self.apply_all_button = ttk.Button(buttons, text="apply to all", command=self.apply_to_all)
        self.new_button = ttk.Button(buttons, text="new grid", command=self.new_grid)
        self.apply_cycle_button.grid(row=0, column=0, padx=(0, 4))
        self.apply_all_button.grid(row=0, column=1, padx=(0, 4))
        self.new_button.grid(row=0, column=2)
        self.frame.columnconfigure(0, weight=1)

        c = self.canvas
        right, middle = ("2", "3") if c.tk.call("tk", "windowingsystem") == "aqua" else ("3", "2")
        c.bind("<ButtonPress-1>", self._left_click)
        c.bind(f"<ButtonPress-{right}>", self._paint_press)
        c.bind(f"<B{right}-Motion>", self._paint_motion)
        c.bind(f"<ButtonRelease-{right}>", lambda e: setattr(self, "_last_paint", None))
        c.bind(f"<ButtonPress-{middle}>", lambda e: self.toggle_paint_mode())
        c.bind("<Configure>", lambda e: self._layout())
        self.set_grid(grid)

    # Model ---------------------------------------------------------------------------
    @property
    def timing(self) -> Timing:
        return self.grid.timing

    @property
    def cycle(self) -> int:
        """Chosen cycle, 1 … number of cycles."""
        return join_cycle(self.tens_var.get(), self.units_var.get(), self.timing.n_cycles)

    def set_cycle(self, cycle: int) -> None:
        cycle = max(1, min(self.timing.n_cycles, int(cycle)))
        tens, units = split_cycle(cycle)
        self.tens_var.set(str(tens))
        self.units_var.set(str(units))
        self._cycle_changed()

    def set_grid(self, grid: GaitGrid) -> None:
        """Show another grid (a new timing rebuilds the cells)."""
        self.grid = grid
        n = grid.timing.n_cycles
        self.tens.configure(to=n // 10)
        self.tens.configure(state="readonly" if n >= 10 else "disabled")
        self._cycle_changed()
        t = grid.timing
        self.info_var.set(
            f"total time {t.total_time:g} s · cycle period {t.cycle_period:g} s ({t.n_cycles} "
            f"cycle{'s' if t.n_cycles != 1 else ''}) · gait period {t.gait_period:g} s "
            f"({t.n_slots} slots, {t.slots_per_cycle} per cycle)")
        self._show_mode()
        self._rebuild()

    def _cycle_changed(self) -> None:
        n = self.timing.n_cycles
        cycle = self.cycle
        tens, units = split_cycle(cycle)
        if self.tens_var.get() != str(tens) or self.units_var.get() != str(units):
            self.tens_var.set(str(tens))
            self.units_var.set(str(units))
        self.cycle_var.set(f"= cycle {cycle} of {n}")

    def _changed(self) -> None:
        self.refresh()
        self.on_change()

    # Actions -------------------------------------------------------------------------
    def apply_to_cycle(self) -> None:
        self.grid.apply_preset(self.move_var.get(), self.cycle - 1)
        self._changed()

    def apply_to_all(self) -> None:
        self.grid.apply_preset(self.move_var.get(), None)
        self._changed()

    def new_grid(self) -> bool:
        """All swing; asks first when the grid has contacts. Returns whether it cleared."""
        if not self.grid.is_blank() and not self.confirm(
                "New grid", "Discard the painted gait grid and start from all swing?"):
            return False
        self.grid.clear()
        self._changed()
        return True

    def toggle_paint_mode(self) -> None:
        self.paint_contact = not self.paint_contact
        self._show_mode()

    def _show_mode(self) -> None:
        what = "CONTACT" if self.paint_contact else "SWING"
        self.mode_var.set(f"right-drag paints {what} (middle click switches) · left click toggles a cell")

    # Geometry ------------------------------------------------------------------------
    def _layout(self) -> None:
        avail = max(100, self.canvas.winfo_width() - LABEL_WIDTH - 2)
        w = min(MAX_CELL_WIDTH, max(MIN_CELL_WIDTH, avail / self.grid.n_slots))
        if abs(w - self._cell_w) > 1e-6:
            self._rebuild()

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(leg, slot) under the canvas-window point (x, y) px, or None."""
        cx = self.canvas.canvasx(x)
        slot = int((cx - LABEL_WIDTH) // self._cell_w)
        leg = int((y - HEADER_HEIGHT) // CELL_HEIGHT)
        if cx < LABEL_WIDTH or y < HEADER_HEIGHT or not (0 <= leg < 4 and 0 <= slot < self.grid.n_slots):
            return None
        return leg, slot

    def cell_centre(self, leg: int, slot: int) -> tuple[float, float]:
        """Window coordinates (px) of the centre of a cell (for tests and scripts)."""
        x = LABEL_WIDTH + (slot + 0.5) * self._cell_w - self.canvas.canvasx(0)
        return x, HEADER_HEIGHT + (leg + 0.5) * CELL_HEIGHT

    def _rebuild(self) -> None:
        c = self.canvas
        c.delete("all")
        self._cell_items.clear()
        self._cell_fill.clear()
        n = self.grid.n_slots
        avail = max(100, c.winfo_width() - LABEL_WIDTH - 2) if c.winfo_width() > 1 else 600 - LABEL_WIDTH
        self._cell_w = w = min(MAX_CELL_WIDTH, max(MIN_CELL_WIDTH, avail / n))
        spc = self.timing.slots_per_cycle
        total_w = LABEL_WIDTH + n * w + 2
        c.configure(scrollregion=(0, 0, total_w, HEADER_HEIGHT + 4 * CELL_HEIGHT + 2))
        if total_w > max(c.winfo_width(), 100) + 1:
            self.xscroll.grid()
        else:
            self.xscroll.grid_remove()
            c.xview_moveto(0.0)
        for leg, name in enumerate(LEGS):
            c.create_text(4, HEADER_HEIGHT + (leg + 0.5) * CELL_HEIGHT, text=name, anchor="w",
                          font=("TkDefaultFont", 9, "bold"))
        label_every = max(1, int(math.ceil(24 / max(w * spc, 1e-6))))
        for cyc in range(self.timing.n_cycles):
            x0 = LABEL_WIDTH + cyc * spc * w
            if cyc % label_every == 0:
                c.create_text(x0 + 2, HEADER_HEIGHT / 2, text=str(cyc + 1), anchor="w",
                              font=("TkDefaultFont", 8), fill="#37474f")
        pad = 1 if w >= 10 else 0
        for leg in range(4):
            y0 = HEADER_HEIGHT + leg * CELL_HEIGHT
            for slot in range(n):
                x0 = LABEL_WIDTH + slot * w
                fill = cell_colour(leg, slot // spc, bool(self.grid.cells[leg, slot]))
                item = c.create_rectangle(x0 + pad, y0 + 1, x0 + w - pad, y0 + CELL_HEIGHT - 1,
                                          fill=fill, outline="#ffffff" if pad else "", width=1)
                self._cell_items[(leg, slot)] = item
                self._cell_fill[(leg, slot)] = fill
        for cyc in range(1, self.timing.n_cycles):
            x = LABEL_WIDTH + cyc * spc * w
            c.create_line(x, HEADER_HEIGHT - 4, x, HEADER_HEIGHT + 4 * CELL_HEIGHT, fill="#ffffff",
                          width=2)

    def refresh(self) -> None:
        """Recolour the cells that differ from the model."""
        if self.grid.cells.shape[1] * 4 != len(self._cell_items):
            self._rebuild()
            return
        spc = self.timing.slots_per_cycle
        for (leg, slot), item in self._cell_items.items():
            fill = cell_colour(leg, slot // spc, bool(self.grid.cells[leg, slot]))
            if self._cell_fill[(leg, slot)] != fill:
                self.canvas.itemconfigure(item, fill=fill)
                self._cell_fill[(leg, slot)] = fill

    def cell_fill(self, leg: int, slot: int) -> str:
        """The colour the canvas shows for a cell."""
        return self.canvas.itemcget(self._cell_items[(leg, slot)], "fill")

    # Mouse ---------------------------------------------------------------------------
    def _left_click(self, event) -> None:
        cell = self.cell_at(event.x, event.y)
        if cell is not None:
            self.grid.toggle(*cell)
            self._changed()

    def _paint_press(self, event) -> None:
        self._last_paint = (event.x, event.y)
        cell = self.cell_at(event.x, event.y)
        if cell is not None:
            self._paint([cell])

    def _paint_motion(self, event) -> None:
        last = self._last_paint or (event.x, event.y)
        self._last_paint = (event.x, event.y)
        cells = cells_on_segment(last[0], last[1], event.x, event.y, self.cell_at,
                                 step=min(self._cell_w, CELL_HEIGHT) / 2.0)
        self._paint(cells)

    def _paint(self, cells) -> None:
        changed = False
        for leg, slot in cells:
            if bool(self.grid.cells[leg, slot]) != self.paint_contact:
                self.grid.set(leg, slot, self.paint_contact)
                changed = True
        if changed:
            self._changed()


def grid_for_timing(grid: GaitGrid, timing: Timing) -> GaitGrid:
    """The grid carried over to a new timing (cells kept by time)."""
    return grid if timing == grid.timing else grid.retimed(timing)
