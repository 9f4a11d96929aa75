import numpy as np
import pytest

from quadruped_gui.errors import InputError
from quadruped_gui.schedule.gait import (PRESETS, GaitGrid, Timing, offered_cycle_periods, offered_dts, offered_gait_periods, preset_cycle, preset_name)

LF, LH, RF, RH = range(4)


def test_knot_count_rounds_instead_of_truncating():
    t = Timing(2.0, 1.0, 0.5, 0.1)
    assert t.n_knots == 21  # 2/0.1 is 19.999… in floating point
    assert Timing(3.0, 1.0, 0.1, 0.1).n_knots == 31
    assert Timing(20.0, 1.0, 0.5, 0.01).n_knots == 2001
    np.testing.assert_allclose(t.times[-1], 2.0)


def test_knot_slots_and_last_knot():
    t = Timing(1.0, 0.5, 0.25, 0.05)  # 4 slots of 5 steps
    slots = t.knot_slots()
    assert list(slots[:6]) == [0, 0, 0, 0, 0, 1]
    assert slots[-1] == 3 and slots[-2] == 3
    assert t.n_cycles == 2 and t.slots_per_cycle == 2 and t.n_slots == 4 and t.steps_per_slot == 5


@pytest.mark.parametrize("args, words", [
    ((0.4, 0.5, 0.1, 0.05), "total time"),
    ((25, 1, 0.5, 0.05), "total time"),
    ((2, 0.75, 0.25, 0.05), "whole number of cycles"),
    ((2, 1, 0.3, 0.1), "whole number of gait periods"),
    ((2, 1, 0.25, 0.1), "whole number of steps"),
    ((2, 1, 0.5, 0.2), "dt"),
    ((2, 1, "a", 0.1), "gait period"),
])
def test_impossible_timings_are_refused(args, words):
    with pytest.raises(InputError, match=words):
        Timing(*args)


def test_offered_values_divide_evenly():
    assert offered_cycle_periods(3.0) == [0.5, 1.0, 1.5, 3.0]
    for c in offered_cycle_periods(20.0):
        for g in offered_gait_periods(c):
            for d in offered_dts(g):
                Timing(20.0, c, g, d)  # never raises
    assert 0.3 not in offered_gait_periods(1.0)
    assert offered_dts(0.25) == [0.01, 0.025, 0.05]
    # the original program's values are all offered
    for c in (0.5, 1, 2, 3, 4, 5, 10):
        assert c in offered_cycle_periods(60.0) or c > 20
    for g in (0.1, 0.2, 0.5, 1, 2, 3, 4, 5):
        assert g in offered_gait_periods(g)


@pytest.mark.parametrize("n", range(1, 17))
def test_presets_keep_their_meaning_for_any_slot_count(n):
    walk = preset_cycle("walk", n)
    assert ((~walk).sum(axis=0) <= 1).all()  # at most one leg swings
    if n >= 4:
        assert (~walk).any(axis=1).all()  # every leg swings once
    trot = preset_cycle("trot", n)
    assert (trot[LF] == trot[RH]).all() and (trot[RF] == trot[LH]).all() and (trot[LF] != trot[RF]).all()
    pace = preset_cycle("pace", n)
    assert (pace[LF] == pace[LH]).all() and (pace[RF] == pace[RH]).all() and (pace[LF] != pace[RF]).all()
    run = preset_cycle("run", n)
    assert (run[LF] == run[RF]).all() and (run[LH] == run[RH]).all()
    assert not (run[LF] & run[LH]).any()  # never both pairs down
    jump = preset_cycle("jump", n)
    assert (jump == jump[0]).all()
    if n >= 3:
        assert (~run.any(axis=0)).any() and (~jump.any(axis=0)).any()  # flight phases
    for name in PRESETS:
        c = preset_cycle(name, n)
        assert c.shape == (4, n)
        if name != "all S" and n >= 3:  # n ≥ the presets' phase counts
            assert c[:, 0].any() and c[:, -1].any(), f"{name} must start and end with feet down"
    assert preset_cycle("all C", n).all() and not preset_cycle("all S", n).any()


def test_preset_pictures_for_four_slots():
    rows = lambda name: ["".join("C" if c else "." for c in r) for r in preset_cycle(name, 4)]
    assert rows("walk") == ["C.CC", ".CCC", "CCC.", "CC.C"]
    assert rows("trot") == ["CC..", "..CC", "..CC", "CC.."]
    assert rows("run") == ["...C", "CC..", "...C", "CC.."]
    assert rows("jump") == ["CC.C"] * 4


def test_preset_names():
    assert preset_name("race") == "pace"
    assert preset_name("ALL c") == "all C"
    with pytest.raises(InputError, match="unknown move type"):
        preset_name("gallop")


def test_grid_editing_and_knot_contacts():
    t = Timing(2.0, 1.0, 0.25, 0.05)
    g = GaitGrid(t)
    assert g.is_blank() and g.cells.shape == (4, 8)
    g.apply_preset("trot", cycle=1)
    assert not g.cells[:, :4].any() and g.cells[LF, 4]
    g.apply_preset("all C")
    assert g.cells.all()
    g.toggle(RH, 3)
    assert not g.cells[RH, 3]
    g.set(RH, 3, True)
    assert g.cells[RH, 3]
    g.clear()
    assert g.is_blank()
    g.apply_preset("jump")
    kc = g.knot_contacts()
    assert kc.shape == (41, 4)
    assert kc[0].all() and not kc[10].any() and kc[-1].all()  # slot 2 of a cycle is the flight
    with pytest.raises(InputError, match="cycle"):
        g.apply_preset("walk", cycle=2)


def test_grid_strings_round_trip_and_errors():
    t = Timing(1.0, 0.5, 0.25, 0.05)
    g = GaitGrid.from_presets(t, ["trot", "jump"])
    assert GaitGrid.from_strings(t, g.to_strings()).to_strings() == g.to_strings()
    with pytest.raises(InputError, match="row LH has 3 slots"):
        GaitGrid.from_strings(t, ["CCCC", "CCC", "CCCC", "CCCC"])
    with pytest.raises(InputError, match="use only C and S"):
        GaitGrid.from_strings(t, ["CCCC", "CCXC", "CCCC", "CCCC"])
    with pytest.raises(InputError, match="one move type per cycle"):
        GaitGrid.from_presets(t, ["trot"])


def test_retimed_keeps_cells_by_time():
    g = GaitGrid.from_presets(Timing(1.0, 0.5, 0.25, 0.05), ["trot", "all C"])
    g2 = g.retimed(Timing(2.0, 0.5, 0.125, 0.025))
    assert g2.cells.shape == (4, 16)
    np.testing.assert_array_equal(g2.cells[:, 0:8:2], g.cells)
    assert not g2.cells[:, 8:].any()  # beyond the old total time: swing
