"""Every message appears next to its cause and in view (issue: the window on a laptop
screen): a refused field's message under that field, START's refusal naming the field and
bringing it into view, an export's "Wrote …" where the user looks, whatever the side
panel shows. Each test failed on the code before."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")

from test_plan_panels import open_plan, patched_dialog, settle  # noqa: E402
from test_window import inside_window, pump, running_app, show_tab, type_in  # noqa: E402


@pytest.fixture
def app(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    with running_app("thread", "1346x678+0+0") as a:  # as opened on a 1366 × 768 screen
        yield a


def in_tab_view(app, widget) -> bool:
    """Mapped, inside the window and inside the visible part of its scrolled tab."""
    if not inside_window(app, widget):
        return False
    for sf in app.side_scrolls.values():
        c = sf.canvas
        if str(widget).startswith(str(c)):
            top, bottom = c.winfo_rooty(), c.winfo_rooty() + c.winfo_height()
            return widget.winfo_rooty() >= top and widget.winfo_rooty() + widget.winfo_reqheight() <= bottom + 1
    return True


def near(field, messages, px=40) -> bool:
    """The message box starts right under the field's entry."""
    gap = messages.frame.winfo_rooty() - (field.entry.winfo_rooty() + field.entry.winfo_height())
    return 0 <= gap <= px


def y_in_form(mf, key) -> int:
    return mf.fields[key].entry.winfo_rooty() - mf.frame.winfo_rooty()


@pytest.mark.parametrize("key", ["max_stance_slope_deg", "friction", "ixz", "mass"])
def test_a_refused_model_value_shows_under_its_field_in_view(app, key):
    """It showed under the ~20-row form, off-screen while a field near the bottom was edited."""
    mf = app.model_form
    f = mf.fields[key]
    show_tab(f.entry)
    pump(app.root, 0.1)
    app.side_scrolls["Robot"].see(f.entry)
    pump(app.root, 0.1)
    above = {k: y_in_form(mf, k) for k in mf.fields}
    type_in(f, "-1e9")
    pump(app.root, 0.2)
    assert f.error and f.error in mf.messages.get()
    assert near(f, mf.messages), (key, mf.messages.frame.winfo_rooty(), f.entry.winfo_rooty())
    assert in_tab_view(app, f.entry) and in_tab_view(app, mf.messages.label)
    # The field edited and those above it do not move.
    order = list(mf.fields)
    for k in order[:order.index(key) + 1]:
        assert y_in_form(mf, k) == above[k], k
    type_in(f, f.committed)  # the kept value again: the message goes home, the fields back
    pump(app.root, 0.2)
    assert mf.messages.get() == "" and mf.messages.under is None
    assert {k: y_in_form(mf, k) for k in mf.fields} == above


def test_a_refused_pose_value_shows_under_its_row(app):
    mf = app.motion_form
    f = mf.fields["initial.px"]
    type_in(f, "abc")
    pump(app.root, 0.2)
    assert "not a number" in mf.messages.get()
    assert near(f, mf.messages) and in_tab_view(app, mf.messages.label)


def test_start_names_the_refused_field_and_brings_it_into_view(app):
    """START said only "A field holds a value that was refused"."""
    from quadruped_gui.model.fields import MODEL_FIELDS

    last = MODEL_FIELDS[-1]
    f = app.model_form.fields[last.key]
    show_tab(app.motion_form.frame)  # the user is on another tab
    app.side_scrolls["Robot"].canvas.yview_moveto(0.0)
    f.var.set("-1e9")  # typed, not applied yet
    pump(app.root, 0.1)
    assert not app.start_solve()
    pump(app.root, 0.3)
    msg = app.outcome
    assert msg.startswith(f"Robot › {last.label}: ") and "Fix it before START" in msg, msg
    assert app.side.select() == str(app.side_tabs["Robot"])
    assert in_tab_view(app, f.entry) and in_tab_view(app, app.model_form.messages.label)
    assert app.root.focus_get() is f.entry


def test_start_names_a_refused_solver_setting(app):
    sp = app.solve_panel
    key, field = next(iter(sp.setting_fields.items()))
    show_tab(app.model_form.frame)
    field.var.set("-5")
    assert not app.start_solve()
    pump(app.root, 0.2)
    assert app.outcome.startswith("Solver › ") and app.side.select() == str(app.side_tabs["Solver"])
    assert app.root.focus_get() is field.entry


def test_wrote_the_csv_shows_in_view_whatever_the_side_panel_shows(app, tmp_path):
    """It showed at the top of the side panel, in the solve's outcome box."""
    open_plan(app)
    before = app.outcome
    show_tab(app.model_form.frame)
    app.side_scrolls["Robot"].canvas.yview_moveto(1.0)
    patched_dialog(app, tmp_path / "run.csv")
    app.file_menu.invoke("Export CSV…")
    settle(app)
    assert app.view.status.startswith("Wrote run.csv: ")
    assert app.outcome == before  # the solve's outcome is kept
    assert inside_window(app, app.view.canvas3d.hover)
    assert app.view.canvas3d.hover_var.get() == app.view.status
