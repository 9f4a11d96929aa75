"""Display-free helpers of the gait-grid editor (``gui/grid_panel.py``): cell colours,
the cycle number by tens and units, the cells under a paint stroke.

Colours (SPEC §5): contact red, yellow, brown, purple for LF, LH, RF, RH; swing blue,
``#000077`` and ``#0000ff`` on alternating cycles.
"""

from __future__ import annotations

import math
from typing import Callable

from .gait import GaitGrid, Timing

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
