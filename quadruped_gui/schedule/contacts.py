"""Runs of contact and where a planted foot stands: the rules every part of the solver shares.

A *run* is a maximal stretch of knots with the same flag (a foot down, a foot in the
air, no foot down).  A foot in contact stays still through its run (the no-slip rows), so
a plan that holds it there takes one knot's position for the whole run: its *planted
knot* (``planted_knot``).  That is knot 0 for a run from the start (the start stance is
fixed), knot K−1 for a run to the goal (the goal stance is fixed), else the run's middle.
The initial guess (``nlp.problem``) and the warm start's mapping (``nlp.warmstart``) hold
the feet so (``hold_planted``); the 3D view's footholds and the gait grid's marks of them
list them (``planted_feet``); swings (``schedule.swing``) and flights
(``nlp.diagnose``) are runs of the same kind.  The independent checker
(``verify.check``) keeps its own loop on purpose: it imports nothing else of the
package.  numpy only.
"""

from __future__ import annotations

import numpy as np


def runs(flags) -> list[tuple[int, int]]:
    """``(first, last)`` knot of every maximal run of True in a (K,) bool array, in order."""
    f = np.asarray(flags, dtype=bool).astype(np.int8)
    edges = np.diff(np.concatenate([[0], f, [0]]))
    return [(int(a), int(b)) for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1)]


def contact_runs(contact) -> list[tuple[int, int, int]]:
    """Every run of contact as (leg, first, last), contact (K, legs) bool; by leg, then time."""
    contact = np.asarray(contact, dtype=bool)
    return [(i, a, b) for i in range(contact.shape[1]) for a, b in runs(contact[:, i])]


def swing_spans(contact) -> list[tuple[int, int, int]]:
    """Every run of swing knots (foot in the air) as (leg, first, last); by leg, then time."""
    return contact_runs(~np.asarray(contact, dtype=bool))


def planted_knot(first: int, last: int, n_knots: int) -> int:
    """The knot whose foot position a contact run ``first … last`` holds (of ``n_knots``):
    0 from the start, ``n_knots − 1`` to the goal, else the middle ``(first + last) // 2``."""
    if first == 0:
        return 0
    if last == n_knots - 1:
        return n_knots - 1
    return (first + last) // 2


def hold_planted(feet: np.ndarray, contact) -> np.ndarray:
    """In place on ``feet`` (K, legs, 3) world m: through every contact run of
    ``contact`` (K, legs) bool, the foot at its planted knot's position.  Returns ``feet``."""
    K = feet.shape[0]
    for i, a, b in contact_runs(contact):
        feet[a:b + 1, i] = feet[planted_knot(a, b, K), i]
    return feet


def planted_feet(feet: np.ndarray, contact) -> list[tuple[int, int, int, int, np.ndarray]]:
    """Where each foot stands in each of its contact runs: ``(leg, first, last, knot,
    position)`` with ``position`` (3,) world m the foot's at the run's ``planted_knot``,
    ``feet`` (K, legs, 3), ``contact`` (K, legs) bool; by leg, then time."""
    K = feet.shape[0]
    out = []
    for i, a, b in contact_runs(contact):
        k = planted_knot(a, b, K)
        out.append((i, a, b, k, np.array(feet[k, i], dtype=float)))
    return out
