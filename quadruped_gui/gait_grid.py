"""The gait-grid editor: the document's 4 legs × slots contact grid, with a time ruler,
visible slot borders, a hover readout, a playhead during replay, and its controls.

Mouse (X11 buttons; on macOS the right button is Button-2 and the middle one Button-3):

* left click toggles a cell;
* right button held paints every cell the pointer crosses (one undo step per drag);
* middle click switches painting between contact and swing;
* a click on the ruler (the time scale above the cells) jumps the replay there;
* Ctrl+wheel (or − / +) zooms; cells are never narrower than ``MIN_CELL_WIDTH`` px: a
  grid wider than the panel scrolls sideways.

Colours (SPEC §5): contact red, yellow, brown, purple for LF, LH, RF, RH; swing blue,
``#000077`` and ``#0000ff`` on alternating cycles.
"""

from __future__ import annotations

import math
import tkinter as tk
from tkinter import ttk
from typing import Callable

import numpy as np

from .schedule.gait import PRESETS, GaitGrid, Timing, preset_cycle
from .srbd import LEGS
from .gui.document import Document
from .gui.widgets import INFO_COLOUR, Tooltip

CONTACT_COLOURS = ("#ff0000", "#ffd700", "#a0522d", "#9932cc")  # LF LH RF RH
SWING_COLOURS = ("#000077", "#0000ff")  # alternate per cycle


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


def grid_for_timing(grid: GaitGrid, timing: Timing) -> GaitGrid:
    """The grid carried over to a new timing (cells kept by time)."""
    return grid if timing == grid.timing else grid.retimed(timing)


LABEL_WIDTH = 34
RULER_HEIGHT = 20
CELL_HEIGHT = 24
MIN_CELL_WIDTH = 12
MAX_CELL_WIDTH = 96
BORDER = "#37474f"
PLAYHEAD = "#00c853"
CUSTOM = "(custom)"
RULER_HINT = "click: the replay moves here (▶ plays on from it)"  # what a click on the ruler does


def nice_time_step(px_per_s: float, min_px: float = 48.0) -> float:
    """The smallest of 0.05, 0.1, 0.25, 0.5, 1, 2, 5 … s that puts ticks ≥ ``min_px`` apart."""
    for step in (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0):
        if step * px_per_s >= min_px:
            return step
    return 20.0


def preset_of(cells: np.ndarray) -> str | None:
    """The preset whose cycle is exactly ``cells`` (4, n), else None."""
    n = cells.shape[1]
    for name in PRESETS:
        if np.array_equal(preset_cycle(name, n), cells):
            return name
    return None


class GridPanel:
    """In ``self.frame``. ``on_seek(t)`` runs on a click on the ruler (t in s)."""

    def __init__(self, parent, doc: Document, on_seek: Callable[[float], None] = lambda t: None):
        self.doc = doc
        self.on_seek = on_seek
        self.frame = ttk.Frame(parent)
        self.paint_contact = True
        self.zoom = 1.0
        self._last_paint = None
        self._drag = 0
        self._cell_items: dict[tuple, int] = {}
        self._cell_fill: dict[tuple, str] = {}
        self._cell_w = 20.0
        self._shape = None
        self._playhead_t: float | None = None
        self.decorations: list[Callable[[], None]] = []  # drawn again after every rebuild
        self.describers: list[Callable[[int, int], str]] = []  # (leg, slot) → more words for the hover readout

        top = ttk.Frame(self.frame)
        top.grid(row=0, column=0, sticky="we")
        self.info_var = tk.StringVar()
        self.hover_var = tk.StringVar()
        ttk.Label(top, textvariable=self.hover_var, foreground=INFO_COLOUR).pack(side="right")
        ttk.Label(top, textvariable=self.info_var).pack(side="left")
        self.mode_var = tk.StringVar()
        ttk.Label(top, textvariable=self.mode_var, foreground=INFO_COLOUR).pack(side="left", padx=(12, 0))
        self.canvas = tk.Canvas(self.frame, height=RULER_HEIGHT + 4 * CELL_HEIGHT + 2, width=600,
                                background="#ffffff", highlightthickness=0)
        self.canvas.grid(row=1, column=0, sticky="ew")
        self.xscroll = ttk.Scrollbar(self.frame, orient="horizontal", command=self.canvas.xview)
        self.canvas.configure(xscrollcommand=self.xscroll.set)
        self.xscroll.grid(row=2, column=0, sticky="ew")

        controls = ttk.Frame(self.frame)
        controls.grid(row=3, column=0, sticky="w", pady=(2, 0))
        ttk.Label(controls, text="cycle").pack(side="left", padx=(0, 3))
        self.tens_var = tk.StringVar(value="0")
        self.units_var = tk.StringVar(value="1")
        self.tens = ttk.Spinbox(controls, from_=0, to=0, width=2, textvariable=self.tens_var,
                                command=self._cycle_changed, state="readonly", wrap=False)
        self.tens.pack(side="left")
        ttk.Label(controls, text="tens").pack(side="left", padx=(1, 4))
        self.units = ttk.Spinbox(controls, from_=1, to=9, width=2, textvariable=self.units_var,
                                 command=self._cycle_changed, state="readonly", wrap=False)
        self.units.pack(side="left")
        ttk.Label(controls, text="units").pack(side="left", padx=(1, 4))
        self.cycle_var = tk.StringVar()
        ttk.Label(controls, textvariable=self.cycle_var, width=12).pack(side="left", padx=(0, 6))
        ttk.Label(controls, text="move type").pack(side="left", padx=(0, 3))
        self.move_var = tk.StringVar(value="trot")
        self.move = ttk.Combobox(controls, values=PRESETS, textvariable=self.move_var, width=7,
                                 state="readonly")
        self.move.pack(side="left", padx=(0, 6))
        # The actions on a row of their own: the grid's column is narrow on a small screen.
        controls = ttk.Frame(self.frame)
        controls.grid(row=4, column=0, sticky="w", pady=(2, 0))
        self.apply_cycle_button = ttk.Button(controls, text="apply to cycle", command=self.apply_to_cycle)
        self.apply_all_button = ttk.Button(controls, text="apply to all", command=self.apply_to_all)
        self.new_button = ttk.Button(controls, text="new grid", command=self.new_grid)
        for b in (self.apply_cycle_button, self.apply_all_button, self.new_button):
            b.pack(side="left", padx=(0, 4))
        Tooltip(self.new_button, "All swing (Ctrl+Z undoes it)")
        ttk.Button(controls, text="−", width=2, command=lambda: self.set_zoom(self.zoom / 1.5)).pack(
            side="left", padx=(8, 0))
        ttk.Button(controls, text="+", width=2, command=lambda: self.set_zoom(self.zoom * 1.5)).pack(side="left")
        self.frame.columnconfigure(0, weight=1)

        c = self.canvas
        right, middle = ("2", "3") if c.tk.call("tk", "windowingsystem") == "aqua" else ("3", "2")
        c.bind("<ButtonPress-1>", self._left_click)
        c.bind(f"<ButtonPress-{right}>", self._paint_press)
        c.bind(f"<B{right}-Motion>", self._paint_motion)
        c.bind(f"<ButtonRelease-{right}>", self._paint_release)
        c.bind(f"<ButtonPress-{middle}>", lambda e: self.toggle_paint_mode())
        c.bind("<Motion>", self._hover)
        c.bind("<Leave>", lambda e: self.hover_var.set(""))
        c.bind("<Control-Button-4>", lambda e: self.set_zoom(self.zoom * 1.25))
        c.bind("<Control-Button-5>", lambda e: self.set_zoom(self.zoom / 1.25))
        c.bind("<Shift-Button-4>", lambda e: c.xview_scroll(-3, "units"))
        c.bind("<Shift-Button-5>", lambda e: c.xview_scroll(3, "units"))
        c.bind("<Button-4>", lambda e: c.xview_scroll(-3, "units"))
        c.bind("<Button-5>", lambda e: c.xview_scroll(3, "units"))
        c.bind("<Control-MouseWheel>", lambda e: self.set_zoom(self.zoom * (1.25 if e.delta > 0 else 0.8)))
        c.bind("<MouseWheel>", lambda e: c.xview_scroll(-3 if e.delta > 0 else 3, "units"))
        c.bind("<Configure>", lambda e: self._layout())
        doc.subscribe(self._changed)
        self._show_mode()
        self._changed({"timing", "grid"})

    # Document → grid -------------------------------------------------------------------
    @property
    def timing(self):
        return self.doc.timing

    @property
    def cells(self) -> np.ndarray:
        return self.doc.cells

    def _changed(self, changes) -> None:
        if "timing" in changes or "loaded" in changes:
            t = self.timing
            n = t.n_cycles
            self.tens.configure(to=n // 10, state="readonly" if n >= 10 else "disabled")
            self.set_cycle(self.cycle)
            self.info_var.set(f"{t.total_time:g} s · {n} cycle{'s' if n != 1 else ''} of {t.cycle_period:g} s · "
                              f"{t.n_slots} slots of {t.gait_period:g} s ({t.slots_per_cycle} per cycle)")
            self._rebuild()
        elif "grid" in changes:
            self.refresh()
            self._show_move()

    # Cycle and move type ---------------------------------------------------------------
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

    def _units_range(self, tens: int) -> tuple[int, int]:
        """The units offered with ``tens``: only those that make a cycle 1 … n."""
        n = self.timing.n_cycles
        return (1 if tens == 0 else 0), min(9, n - 10 * tens)

    def _cycle_changed(self) -> None:
        n = self.timing.n_cycles
        try:
            tens = min(max(int(self.tens_var.get()), 0), n // 10)
        except ValueError:
            tens = 0
        lo, hi = self._units_range(tens)
        self.units.configure(from_=lo, to=hi)
        try:
            units = int(self.units_var.get())
        except ValueError:
            units = lo
        units = min(max(units, lo), hi)
        self.tens_var.set(str(tens))
        self.units_var.set(str(units))
        self.cycle_var.set(f"= cycle {self.cycle} of {n}")
        self._show_move()

    def _show_move(self) -> None:
        """The move type box says what the chosen cycle holds (or "(custom)")."""
        spc = self.timing.slots_per_cycle
        c = self.cycle - 1
        name = preset_of(self.cells[:, c * spc:(c + 1) * spc])
        self.move_var.set(name or CUSTOM)

    def _chosen_move(self) -> str | None:
        name = self.move_var.get()
        return name if name in PRESETS else None

    # Actions ---------------------------------------------------------------------------
    def apply_to_cycle(self) -> None:
        name = self._chosen_move()
        if name:
            self.doc.apply_preset(name, self.cycle - 1)

    def apply_to_all(self) -> None:
        name = self._chosen_move()
        if name:
            self.doc.apply_preset(name, None)

    def new_grid(self) -> bool:
        """All swing (undoable)."""
        return self.doc.clear_grid()

    def toggle_paint_mode(self) -> None:
        self.paint_contact = not self.paint_contact
        self._show_mode()

    def _show_mode(self) -> None:
        what = "CONTACT" if self.paint_contact else "SWING"
        self.mode_var.set(f"right-drag paints {what}")

    # Geometry --------------------------------------------------------------------------
    def set_zoom(self, zoom: float) -> None:
        self.zoom = min(max(zoom, 0.1), 20.0)
        self._rebuild()

    def _fit_width(self) -> float:
        c = self.canvas
        width = c.winfo_width() if c.winfo_width() > 1 else int(c["width"])
        avail = max(100, width - LABEL_WIDTH - 2)
        fitted = min(MAX_CELL_WIDTH, max(MIN_CELL_WIDTH, avail / self.timing.n_slots))
        return max(MIN_CELL_WIDTH, min(4 * MAX_CELL_WIDTH, self.zoom * fitted))

    def _layout(self) -> None:
        if abs(self._fit_width() - self._cell_w) > 1e-6:
            self._rebuild()
        else:
            self._update_scroll()

    def _update_scroll(self) -> None:
        c = self.canvas
        total_w = LABEL_WIDTH + self.timing.n_slots * self._cell_w + 2
        c.configure(scrollregion=(0, 0, total_w, RULER_HEIGHT + 4 * CELL_HEIGHT + 2))
        width = c.winfo_width() if c.winfo_width() > 1 else int(c["width"])
        if total_w > width + 1:
            self.xscroll.grid()
        else:
            self.xscroll.grid_remove()
            c.xview_moveto(0.0)

    def x_of_time(self, t: float) -> float:
        """Canvas x (scrolled coordinates) of time ``t`` (s)."""
        return LABEL_WIDTH + t / self.timing.gait_period * self._cell_w

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(leg, slot) under the canvas-window point (x, y) px, or None."""
        cx = self.canvas.canvasx(x)
        slot = int((cx - LABEL_WIDTH) // self._cell_w)
        leg = int((y - RULER_HEIGHT) // CELL_HEIGHT)
        if cx < LABEL_WIDTH or y < RULER_HEIGHT or not (0 <= leg < 4 and 0 <= slot < self.timing.n_slots):
            return None
        return leg, slot

    def cell_centre(self, leg: int, slot: int) -> tuple[float, float]:
        """Window coordinates (px) of the centre of a cell (for tests and scripts)."""
        x = LABEL_WIDTH + (slot + 0.5) * self._cell_w - self.canvas.canvasx(0)
        return x, RULER_HEIGHT + (leg + 0.5) * CELL_HEIGHT

    @property
    def cell_width(self) -> float:
        return self._cell_w

    def _rebuild(self) -> None:
        c = self.canvas
        c.delete("all")
        self._cell_items.clear()
        self._cell_fill.clear()
        t = self.timing
        n, spc = t.n_slots, t.slots_per_cycle
        self._cell_w = w = self._fit_width()
        self._shape = (4, n)
        self._update_scroll()
        # Ruler: time ticks, cycle numbers.
        step = nice_time_step(w / t.gait_period)
        k = 0
        while k * step <= t.total_time + 1e-9:
            x = self.x_of_time(k * step)
            c.create_line(x, RULER_HEIGHT - 5, x, RULER_HEIGHT, fill="#607080", tags=("ruler",))
            c.create_text(x + 2, 1, text=f"{k * step:g}", anchor="nw", font=("TkDefaultFont", 7),
                          fill="#37474f", tags=("ruler",))
            k += 1
        c.create_text(2, 1, text="t (s)", anchor="nw", font=("TkDefaultFont", 7), fill="#607080")
        for leg, name in enumerate(LEGS):
            c.create_text(4, RULER_HEIGHT + (leg + 0.5) * CELL_HEIGHT, text=name, anchor="w",
                          font=("TkDefaultFont", 9, "bold"))
        cells = self.cells
        for leg in range(4):
            y0 = RULER_HEIGHT + leg * CELL_HEIGHT
            for slot in range(n):
                x0 = LABEL_WIDTH + slot * w
                fill = cell_colour(leg, slot // spc, bool(cells[leg, slot]))
                item = c.create_rectangle(x0, y0 + 1, x0 + w, y0 + CELL_HEIGHT - 1, fill=fill,
                                          outline=BORDER, width=1)
                self._cell_items[(leg, slot)] = item
                self._cell_fill[(leg, slot)] = fill
        for cyc in range(1, t.n_cycles):
            x = LABEL_WIDTH + cyc * spc * w
            c.create_line(x, RULER_HEIGHT - 2, x, RULER_HEIGHT + 4 * CELL_HEIGHT, fill="#ffffff", width=3)
        self._playhead = c.create_line(0, 0, 0, 0, fill=PLAYHEAD, width=3, state="hidden")
        self.set_playhead(self._playhead_t)
        for fn in self.decorations:
            fn()

    def refresh(self) -> None:
        """Recolour the cells that differ from the document."""
        if self.cells.shape != self._shape:
            self._rebuild()
            return
        spc = self.timing.slots_per_cycle
        cells = self.cells
        for (leg, slot), item in self._cell_items.items():
            fill = cell_colour(leg, slot // spc, bool(cells[leg, slot]))
            if self._cell_fill[(leg, slot)] != fill:
                self.canvas.itemconfigure(item, fill=fill)
                self._cell_fill[(leg, slot)] = fill

    def cell_fill(self, leg: int, slot: int) -> str:
        """The colour the canvas shows for a cell."""
        return self.canvas.itemcget(self._cell_items[(leg, slot)], "fill")

    def set_playhead(self, t: float | None) -> None:
        """The replay time as a line over the grid (None hides it)."""
        self._playhead_t = t
        c = self.canvas
        if t is None:
            c.itemconfigure(self._playhead, state="hidden")
            return
        x = self.x_of_time(min(max(t, 0.0), self.timing.total_time))
        c.coords(self._playhead, x, 0, x, RULER_HEIGHT + 4 * CELL_HEIGHT)
        c.itemconfigure(self._playhead, state="normal")
        c.tag_raise(self._playhead)

    # Mouse -----------------------------------------------------------------------------
    def _hover(self, event) -> None:
        cell = self.cell_at(event.x, event.y)
        if cell is None:
            cx = self.canvas.canvasx(event.x)
            if event.y < RULER_HEIGHT and cx >= LABEL_WIDTH:
                t = (cx - LABEL_WIDTH) / self._cell_w * self.timing.gait_period
                if t <= self.timing.total_time:
                    self.hover_var.set(f"t = {t:.2f} s · {RULER_HINT}")
                    return
            self.hover_var.set("")
            return
        self.hover_var.set(self.describe(*cell))

    def describe(self, leg: int, slot: int) -> str:
        """The hover readout of a cell: leg, slot, cycle, time span, state."""
        t = self.timing
        t0, t1 = slot * t.gait_period, (slot + 1) * t.gait_period
        state = "contact" if self.cells[leg, slot] else "swing"
        words = [w for w in (fn(leg, slot) for fn in self.describers) if w]
        return (f"{LEGS[leg]} · slot {slot + 1} of {t.n_slots} (cycle {slot // t.slots_per_cycle + 1}) · "
                f"{t0:.3g}–{t1:.3g} s · {state}" + "".join(f" · {w}" for w in words))

    def _left_click(self, event) -> None:
        cx = self.canvas.canvasx(event.x)
        if event.y < RULER_HEIGHT and cx >= LABEL_WIDTH:
            t = (cx - LABEL_WIDTH) / self._cell_w * self.timing.gait_period
            self.on_seek(min(max(t, 0.0), self.timing.total_time))
            return
        cell = self.cell_at(event.x, event.y)
        if cell is not None:
            cells = self.cells.copy()
            cells[cell] = not cells[cell]
            self.doc.set_cells(cells, "toggle a cell")
            self.hover_var.set(self.describe(*cell))  # the cell's new state, before the pointer moves

    def _paint_press(self, event) -> None:
        self._drag += 1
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

    def _paint_release(self, event) -> None:
        self._last_paint = None
        self.doc.end_merge()

    def _paint(self, cells) -> None:
        grid = self.cells.copy()
        for leg, slot in cells:
            grid[leg, slot] = self.paint_contact
        self.doc.set_cells(grid, "paint", merge=("paint", self._drag))
        if cells:
            self.hover_var.set(self.describe(*list(cells)[-1]))
