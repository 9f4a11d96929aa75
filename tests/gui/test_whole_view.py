"""F11 / F12 (and View's radio entries): the 3D view or the plan view takes the whole
window, and back, with nothing lost."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")

from test_window import pump, running_app  # noqa: E402


def key(app, keysym):
    app.root.focus_force()
    pump(app.root, 0.05)
    app.root.event_generate(f"<{keysym}>")
    pump(app.root, 0.3)


def test_f11_gives_the_3d_view_the_whole_window_and_f12_the_plan_view_and_back():
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        canvas = app.view.canvas3d.canvas
        h0, w0 = canvas.winfo_height(), canvas.winfo_width()
        grid_h0 = app.grid_panel.frame.winfo_height()
        key(app, "F11")
        assert app.whole == "3d" and not app.side_frame.winfo_ismapped() and not app.lower.winfo_ismapped()
        assert canvas.winfo_height() > h0 + 150 and canvas.winfo_width() > w0 + 300
        assert app.replay_bar.frame.winfo_ismapped()  # the replay stays with the 3D view
        key(app, "F12")  # straight to the plan view
        assert app.whole == "plan" and not app.view.frame.winfo_ismapped() and app.lower.winfo_ismapped()
        assert app.grid_panel.frame.winfo_height() > grid_h0 + 150
        key(app, "F12")  # and back: every pane again
        assert app.whole is None
        assert app.side_frame.winfo_ismapped() and app.view.frame.winfo_ismapped() and app.lower.winfo_ismapped()
        assert [str(p) for p in app.view_column.panes()] == [str(app.view.frame), str(app.lower)]
        app.whole_var.set("3d")  # the View menu's radio entries do the same
        app.show_whole("3d")
        assert app.whole == "3d"
        app.show_whole(None)
        assert app.side_frame.winfo_ismapped()


def test_a_window_closed_with_one_view_in_it_remembers_the_panes_as_they_were(config_dir):
    import json
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        side = app.upper.winfo_width() - app.upper.sashpos(0)
        key(app, "F11")
        app.layout.save()
        saved = json.loads(app.layout.path.read_text())
        assert abs(saved["side"] - side) <= 2 and saved["lower"] > 0
