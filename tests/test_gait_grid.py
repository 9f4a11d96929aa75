"""Display-free parts of the gait-grid editor (the model is gait.GaitGrid)."""

from quadruped_gui.schedule.gait import GaitGrid, Timing
from quadruped_gui.gait_grid import (CONTACT_COLOURS, SWING_COLOURS, cell_colour, cells_on_segment, grid_for_timing, join_cycle, split_cycle)


def test_colours_follow_the_spec():
    assert [cell_colour(i, 0, True) for i in range(4)] == list(CONTACT_COLOURS)
    assert CONTACT_COLOURS[0] == "#ff0000"  # LF red
    assert cell_colour(2, 0, False) == "#000077" and cell_colour(2, 1, False) == "#0000ff"
    assert cell_colour(0, 2, False) == SWING_COLOURS[0]


def test_cycle_by_tens_and_units_is_clamped():
    assert split_cycle(37) == (3, 7) and split_cycle(5) == (0, 5)
    assert join_cycle(3, 7, 40) == 37
    assert join_cycle(9, 9, 40) == 40
    assert join_cycle(0, 0, 40) == 1
    assert join_cycle("x", 3, 4) == 1


def locate_grid(cell_w=10.0, cell_h=20.0, n=20):
    def locate(x, y):
        leg, slot = int(y // cell_h), int(x // cell_w)
        if x < 0 or y < 0 or not (0 <= leg < 4 and 0 <= slot < n):
            return None
        return leg, slot
    return locate


def test_segment_crosses_every_cell_even_on_a_fast_drag():
    cells = cells_on_segment(5, 10, 195, 10, locate_grid(), step=5)
    assert cells == [(0, s) for s in range(20)]
    diag = cells_on_segment(5, 5, 55, 75, locate_grid(), step=5)
    assert diag[0] == (0, 0) and diag[-1] == (3, 5)
    legs = [c[0] for c in diag]
    assert legs == sorted(legs) and set(legs) == {0, 1, 2, 3}
    assert cells_on_segment(-50, -50, -10, -10, locate_grid(), step=5) == []


def test_grid_for_timing_keeps_cells_by_time():
    t = Timing(2.0, 1.0, 0.25, 0.05)
    g = GaitGrid(t)
    g.apply_preset("trot")
    assert grid_for_timing(g, t) is g
    t2 = Timing(2.0, 1.0, 0.125, 0.025)
    g2 = grid_for_timing(g, t2)
    assert g2.cells.shape == (4, 16)
    assert (g2.cells[:, ::2] == g.cells).all() and (g2.cells[:, 1::2] == g.cells).all()
