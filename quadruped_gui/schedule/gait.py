"""Timing rules, the gait grid and its presets (display-free).

Timing
------
``total_time`` t_f ∈ [0.5, 20] s, ``cycle_period`` T_c ∈ [0.5, 10] s, ``gait_period``
(slot) T_g ∈ [0.1, 5] s, ``dt`` ∈ [0.01, 0.1] s, with ``t_f/T_c`` cycles,
``T_c/T_g`` slots per cycle and ``T_g/dt`` steps per slot all whole numbers.
Knots ``K = t_f/dt + 1`` (rounded, never truncated) at ``t_k = k·dt``; knot ``k`` and
the force interval that starts at it belong to slot ``⌊k / (T_g/dt)⌋`` (the last knot
to the last slot).

Presets
-------
A preset is a sequence of P equal phases per cycle; each phase says which legs are in
contact.  Slot ``j`` of a cycle of ``n`` slots takes the phase in force at its start,
``⌊j·P/n⌋``, so the first slot is always the first phase, the last slot the last phase
(for n ≥ P), and every phase appears once n ≥ P.  ``C`` contact, ``.`` swing; shown for
n = 4 and n = 6 slots per cycle::

    walk  (P=4)  LF  C.CC  / CC.CCC      one leg swings at a time, in the
                 LH  .CCC  / ..CCCC      lateral sequence LH, LF, RH, RF;
                 RF  CCC.  / CCCCC.      three feet always on the ground
                 RH  CC.C  / CCC..C
    trot  (P=2)  LF  CC..  / CCC...      diagonal pairs LF+RH / RF+LH alternate
                 LH  ..CC  / ...CCC
                 RF  ..CC  / ...CCC
                 RH  CC..  / CCC...
    pace  (P=2)  LF  CC..  / CCC...      lateral pairs LF+LH / RF+RH alternate
                 LH  CC..  / CCC...      ("race" in the original report)
                 RF  ..CC  / ...CCC
                 RH  ..CC  / ...CCC
    run   (P=3)  LF  ...C  / ....CC      a bound: hind pair stance, flight,
                 LH  CC..  / CC....      front pair stance; consecutive cycles go
                 RF  ...C  / ....CC      from front stance straight to hind stance
                 RH  CC..  / CC....
    jump  (P=3)  all CC.C  / CC..CC      all feet push, flight, all feet land
    all C        every slot contact
    all S        every slot swing

Why these differ from the original program's tables
(contact intervals ``[a, b)`` sampled as ``⌊a·n⌋ ≤ j < ⌊b·n⌋``): those were drawn for
n = 10 and degrade for other n (its walk gives ``.C.C`` for LF at n = 4, its trot loses
its double support); and its run ended every cycle in a flight, so a motion ending
in a run could never stop standing (SPEC §3).  Here every preset except ``all S``
ends each cycle with feet on the ground and starts it with feet on the ground, so
cycles chain and a motion can start from and return to rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from ..errors import InputError
from ..srbd import LEGS, N_LEGS

TOTAL_TIME_RANGE = (0.5, 20.0)
CYCLE_PERIOD_RANGE = (0.5, 10.0)
GAIT_PERIOD_RANGE = (0.1, 5.0)
DT_RANGE = (0.01, 0.1)

# Values offered in the GUI (a superset of the original program's lists).
TOTAL_TIMES = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
CYCLE_PERIODS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 10.0)
GAIT_PERIODS = (0.1, 0.125, 0.2, 0.25, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0)
DTS = (0.01, 0.02, 0.025, 0.05, 0.1)


def whole_ratio(a: float, b: float) -> int | None:
    """``a / b`` when it is a whole number ≥ 1 (within rounding), else None."""
    r = a / b
    n = int(round(r))
    if n >= 1 and abs(r - n) <= 1e-9 * max(1.0, r):
        return n
    return None


def _in_range(name: str, value, bounds) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number of seconds, got {value!r}") from None
    lo, hi = bounds
    if not (lo - 1e-12 <= x <= hi + 1e-12):
        raise InputError(f"{name}: must be between {lo:g} and {hi:g} s, got {x:g}")
    return x


@dataclass(frozen=True)
class Timing:
    """Validated timing of a motion (all in seconds)."""

    total_time: float
    cycle_period: float
    gait_period: float
    dt: float

    def __post_init__(self):
        tf = _in_range("total time", self.total_time, TOTAL_TIME_RANGE)
        tc = _in_range("cycle period", self.cycle_period, CYCLE_PERIOD_RANGE)
        tg = _in_range("gait period", self.gait_period, GAIT_PERIOD_RANGE)
        dt = _in_range("dt", self.dt, DT_RANGE)
        for k, v in (("total_time", tf), ("cycle_period", tc), ("gait_period", tg), ("dt", dt)):
            object.__setattr__(self, k, v)
        if whole_ratio(tf, tc) is None:
            raise InputError(
                f"cycle period: total time {tf:g} s is not a whole number of cycles of {tc:g} s")
        if whole_ratio(tc, tg) is None:
            raise InputError(
                f"gait period: cycle period {tc:g} s is not a whole number of gait periods of {tg:g} s")
        if whole_ratio(tg, dt) is None:
            raise InputError(f"dt: gait period {tg:g} s is not a whole number of steps of {dt:g} s")

    @property
    def n_cycles(self) -> int:
        return whole_ratio(self.total_time, self.cycle_period)

    @property
    def slots_per_cycle(self) -> int:
        return whole_ratio(self.cycle_period, self.gait_period)

    @property
    def n_slots(self) -> int:
        return self.n_cycles * self.slots_per_cycle

    @property
    def steps_per_slot(self) -> int:
        return whole_ratio(self.gait_period, self.dt)

    @property
    def n_knots(self) -> int:
        """K = t_f/dt + 1 (by integers, so 2/0.1 gives 21, not 20)."""
        return self.n_slots * self.steps_per_slot + 1

    @property
    def times(self) -> np.ndarray:
        """(K,) knot times t_k = k·dt, s."""
        return np.arange(self.n_knots) * self.dt

    def knot_slots(self) -> np.ndarray:
        """(K,) slot index of every knot (the last knot belongs to the last slot)."""
        k = np.arange(self.n_knots)
        return np.minimum(k // self.steps_per_slot, self.n_slots - 1)

    def to_dict(self) -> dict:
        return {"total_time": self.total_time, "cycle_period": self.cycle_period,
                "gait_period": self.gait_period, "dt": self.dt}


def offered_cycle_periods(total_time: float) -> list[float]:
    """Cycle periods of ``CYCLE_PERIODS`` that divide ``total_time`` evenly."""
    return [c for c in CYCLE_PERIODS if c <= total_time + 1e-12 and whole_ratio(total_time, c)]


def offered_gait_periods(cycle_period: float) -> list[float]:
    """Gait periods of ``GAIT_PERIODS`` that divide ``cycle_period`` evenly."""
    return [g for g in GAIT_PERIODS if g <= cycle_period + 1e-12 and whole_ratio(cycle_period, g)]


def offered_dts(gait_period: float) -> list[float]:
    """Time steps of ``DTS`` that divide ``gait_period`` evenly."""
    return [d for d in DTS if whole_ratio(gait_period, d)]


# --------------------------------------------------------------------------------------
# Presets.

_C, _S = True, False
#: Each preset: list of phases, each phase the contact flags (LF, LH, RF, RH).
PRESET_PHASES: dict[str, list[tuple[bool, bool, bool, bool]]] = {
    "walk": [(_C, _S, _C, _C), (_S, _C, _C, _C), (_C, _C, _C, _S), (_C, _C, _S, _C)],
    "trot": [(_C, _S, _S, _C), (_S, _C, _C, _S)],
    "pace": [(_C, _C, _S, _S), (_S, _S, _C, _C)],
    "run": [(_S, _C, _S, _C), (_S, _S, _S, _S), (_C, _S, _C, _S)],
    "jump": [(_C, _C, _C, _C), (_S, _S, _S, _S), (_C, _C, _C, _C)],
    "all C": [(_C, _C, _C, _C)],
    "all S": [(_S, _S, _S, _S)],
}
PRESETS = tuple(PRESET_PHASES)
_ALIASES = {"race": "pace", "all c": "all C", "allc": "all C", "all_c": "all C",
            "all s": "all S", "alls": "all S", "all_s": "all S"}


def preset_name(name: str) -> str:
    """Canonical preset name of ``name`` (case-insensitive, "race" = pace)."""
    if not isinstance(name, str):
        raise InputError(f"preset: expected a name, got {name!r}")
    key = name.strip()
    if key in PRESET_PHASES:
        return key
    low = key.lower()
    for canon in PRESET_PHASES:
        if canon.lower() == low:
            return canon
    if low in _ALIASES:
        return _ALIASES[low]
    raise InputError(f"preset: unknown move type {name!r}; expected one of {', '.join(PRESETS)}")


def preset_cycle(name: str, n: int) -> np.ndarray:
    """Contacts (4, n) bool of preset ``name`` over one cycle of ``n`` slots."""
    phases = np.array(PRESET_PHASES[preset_name(name)], dtype=bool)  # (P, 4)
    j = np.arange(n)
    return phases[(j * len(phases)) // n].T.copy()


# --------------------------------------------------------------------------------------
# The grid.


class GaitGrid:
    """The 4 × slots contact grid (rows LF, LH, RF, RH; True = contact).

    A plain model: the GUI draws it and edits it through these methods.
    """

    def __init__(self, timing: Timing, cells: np.ndarray | None = None):
        self.timing = timing
        if cells is None:
            cells = np.zeros((N_LEGS, timing.n_slots), dtype=bool)
        cells = np.asarray(cells, dtype=bool)
        if cells.shape != (N_LEGS, timing.n_slots):
            raise InputError(
                f"gait: expected 4 rows of {timing.n_slots} slots, got shape {cells.shape}")
        self.cells = cells.copy()

    @property
    def n_slots(self) -> int:
        return self.cells.shape[1]

    def copy(self) -> "GaitGrid":
        return GaitGrid(self.timing, self.cells)

    def toggle(self, leg: int, slot: int) -> None:
        self.cells[leg, slot] = not self.cells[leg, slot]

    def set(self, leg: int, slot: int, contact: bool) -> None:
        self.cells[leg, slot] = bool(contact)

    def clear(self) -> None:
        """New grid: all swing."""
        self.cells[:] = False

    def is_blank(self) -> bool:
        return not self.cells.any()

    def apply_preset(self, name: str, cycle: int | None = None) -> None:
        """Apply a preset to one cycle (0-based) or, with ``cycle=None``, to all."""
        n = self.timing.slots_per_cycle
        block = preset_cycle(name, n)
        cycles = range(self.timing.n_cycles) if cycle is None else [cycle]
        for c in cycles:
            if not 0 <= c < self.timing.n_cycles:
                raise InputError(f"cycle: must be between 1 and {self.timing.n_cycles}, got {c + 1}")
            self.cells[:, c * n:(c + 1) * n] = block

    def retimed(self, timing: Timing) -> "GaitGrid":
        """This grid on a new timing: cells are kept by time (each new slot takes the
        state of the old slot at its start time)."""
        old = self.timing
        starts = np.arange(timing.n_slots) * timing.gait_period
        idx = np.floor(starts / old.gait_period + 1e-9).astype(int)
        inside = idx < old.n_slots
        cells = np.zeros((N_LEGS, timing.n_slots), dtype=bool)
        cells[:, inside] = self.cells[:, idx[inside]]
        return GaitGrid(timing, cells)

    def to_strings(self) -> list[str]:
        return ["".join("C" if c else "S" for c in row) for row in self.cells]

    @classmethod
    def from_strings(cls, timing: Timing, rows: Sequence[str]) -> "GaitGrid":
        if not isinstance(rows, (list, tuple)) or len(rows) != N_LEGS:
            raise InputError("gait: expected a list of 4 strings (LF, LH, RF, RH)")
        cells = np.zeros((N_LEGS, timing.n_slots), dtype=bool)
        for i, row in enumerate(rows):
            if not isinstance(row, str):
                raise InputError(f"gait: row {LEGS[i]} must be a string of C and S, got {row!r}")
            if len(row) != timing.n_slots:
                raise InputError(f"gait: row {LEGS[i]} has {len(row)} slots; the timing gives "
                                 f"{timing.n_slots} ({timing.n_cycles} cycles × {timing.slots_per_cycle})")
            bad = set(row.upper()) - {"C", "S"}
            if bad:
                raise InputError(f"gait: row {LEGS[i]} has {''.join(sorted(bad))!r}; use only C and S")
            cells[i] = [c == "C" for c in row.upper()]
        return cls(timing, cells)

    @classmethod
    def from_presets(cls, timing: Timing, presets: Iterable[str]) -> "GaitGrid":
        presets = list(presets)
        if len(presets) != timing.n_cycles:
            raise InputError(f"presets: expected one move type per cycle ({timing.n_cycles}), "
                             f"got {len(presets)}")
        grid = cls(timing)
        for c, name in enumerate(presets):
            grid.apply_preset(name, c)
        return grid

    def knot_contacts(self) -> np.ndarray:
        """(K, 4) bool: leg i in contact at knot k (and during the interval from it)."""
        return self.cells[:, self.timing.knot_slots()].T.copy()


def refuse_impossible_gait(grid: GaitGrid) -> None:
    """Refuse, before any solve, gaits that can have no solution (``InputError``)."""
    cells = grid.cells
    if not cells.any():
        raise InputError("gait: no foot is ever in contact; paint contacts on the grid or apply a move type")
    if not cells[:, -1].any():
        raise InputError("gait: every foot is in the air in the last gait slot; the robot cannot come to "
                         "rest at the goal out of a flight, so put at least one foot down there")
