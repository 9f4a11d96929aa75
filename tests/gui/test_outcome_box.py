"""The outcome under the progress plot is never cut mid-sentence: the box grows to the
text (the not-converged sentence with its hint is four lines at 1366 × 768)."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")

from test_window import pump, running_app  # noqa: E402

LONG = ("Not converged after 3 iterations; largest violation 0.61 rad/s (dynamics, at t = 1.45 s). "
        "Hint: the largest violation falls in a flight of 0.25 s (no foot on the ground from t = 1.50 s): "
        "in the air the body's momentum cannot change, so lengthen the contacts around it or shorten the "
        "flight.")


def test_a_long_outcome_shows_whole_and_a_short_one_gives_the_room_back():
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        box = app.solve_panel.outcome
        short_height = box.frame.winfo_height()
        box.set("outcome", LONG)
        pump(app.root, 0.3)
        assert box.label.winfo_reqheight() <= box.frame.winfo_height()  # every line in view
        assert box.frame.winfo_height() > short_height
        y = box.frame.winfo_rooty() + box.frame.winfo_height()
        assert y <= app.root.winfo_rooty() + app.root.winfo_height()
        box.set("outcome", "Converged: a feasible motion in 23 iterations (0.52 s).")
        pump(app.root, 0.3)
        assert box.frame.winfo_height() == short_height
