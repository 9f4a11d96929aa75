"""The smaller things seen on the window (issue: the window on a laptop screen, item 9):
each test failed on the code before its fix."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.files.results import summary_message  # noqa: E402
from quadruped_gui.gui.logic import SPEEDS  # noqa: E402
from test_window import app, matching_plan, pump, type_in  # noqa: E402,F401


def test_one_iteration_is_singular():
    assert "in 1 iteration (" in summary_message("optimal", 1, 0.1, {})
    assert "after 1 iteration;" in summary_message("max_iter", 1, 0.1, {"dynamics": 0.1})
    assert "Cancelled after 1 iteration." == summary_message("cancelled", 1, None, {})
    assert "in 2 iterations" in summary_message("optimal", 2, None, {})


def test_the_replay_bar_shows_the_time_again_once_an_undo_makes_the_plan_current(app):
    matching_plan(app)
    rb = app.replay_bar
    rb.seek(0.5)
    type_in(app.motion_form.fields["final.px"], "3")
    pump(app.root)
    assert rb.label_var.get() == "plan out of date"
    app.undo()
    pump(app.root)
    assert rb.can_play and rb.label_var.get() == "t =  0.50 / 1.00 s"


def test_the_speed_list_shows_the_multipliers(app):
    rb = app.replay_bar
    combo = [w for w in rb.frame.winfo_children() if w.winfo_class() == "TCombobox"][0]
    values = combo.cget("values")
    assert len(values) == len(SPEEDS)
    for name, factor in SPEEDS.items():
        assert f"{name} ({factor:g}×)" in values
    matching_plan(app)
    rb.speed_var.set(rb.speed_labels["fast"])
    combo.event_generate("<<ComboboxSelected>>")
    rb.play()
    assert rb.clock.speed == SPEEDS["fast"]
    rb.pause()


def test_a_cancelled_solve_leaves_no_fails_here_mark(app):
    """A Cancel is the user's stop, not a failure: no red mark (there was one, at the
    largest violation of the iterate where it stopped)."""
    sp, fm = app.solve_panel, app.failure_mark
    fm.on_result({"status": "max_iter", "failure": {"group": "dynamics", "t": 0.4, "knot": 8, "leg": None,
                                                    "value": 0.3, "unit": "m", "hint": None}})
    assert fm.line_coords() is not None
    assert app.start_solve()
    app.cancel_solve()
    sp.handle(("done", {"format": "quadruped-gui/result@1", "status": "cancelled", "iterations": 3,
                        "message": "Cancelled after 3 iterations.", "scenario": app.doc.to_dict(),
                        "failure": {"group": "dynamics", "t": 0.6, "knot": 12, "leg": "LF", "value": 0.2,
                                    "unit": "m", "hint": None}}))
    pump(app.root)
    assert fm.line_coords() is None and not app.grid_panel.canvas.find_withtag("failure-mark")
    assert "fails here" not in app.outcome


def test_the_rulers_hover_text_says_what_a_click_does(app):
    """It said "click to replay from here" while a click only moves the replay there."""
    matching_plan(app, 4.0, 81)  # the default scenario lasts 4 s
    gp, rb = app.grid_panel, app.replay_bar
    x = int(round(gp.x_of_time(2.0) - gp.canvas.canvasx(0)))
    gp.canvas.event_generate("<Motion>", x=x, y=5)
    text = gp.hover_var.get()
    assert text.startswith("t = 2.0") and "replay moves here" in text and "replay from here" not in text
    gp.canvas.event_generate("<ButtonPress-1>", x=x, y=5)
    pump(app.root)
    assert rb.clock.time() == pytest.approx(2.0, abs=0.05) and not rb.clock.playing  # moved, not playing
    from quadruped_gui.app import MOUSE
    assert dict(MOUSE)["grid: click on the ruler"] == "move the replay to that time"


def test_the_grids_hover_text_follows_a_click_at_once(app):
    """Right after a click toggled a cell, the hover line still gave its old state."""
    gp = app.grid_panel
    x, y = (int(v) for v in gp.cell_centre(0, 1))
    before = "contact" if app.doc.cells[0, 1] else "swing"
    after = "swing" if before == "contact" else "contact"
    gp.canvas.event_generate("<Motion>", x=x, y=y)
    assert gp.hover_var.get().endswith(before)
    gp.canvas.event_generate("<ButtonPress-1>", x=x, y=y)
    assert app.doc.cells[0, 1] == (after == "contact")
    assert gp.hover_var.get().startswith("LF · slot 2 of") and gp.hover_var.get().endswith(after)


def test_the_suggest_dialogs_headers_are_whole(app):
    """The "iterations" header was cut (its 80 px column narrower than the word)."""
    import tkinter.font as tkfont

    d = app.suggest_gaits()
    pump(app.root, 0.2)
    t = d.table
    font = tkfont.nametofont("TkHeadingFont")
    for col in t["columns"]:
        assert t.column(col, "width") >= font.measure(t.heading(col, "text")) + 12, col
    assert sum(t.column(c, "width") for c in t["columns"]) <= t.winfo_width() + 1  # all in view
    d.close()
