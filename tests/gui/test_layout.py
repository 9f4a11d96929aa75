"""The window's layout on laptop screens and the timeline's strips (issue: the window on a
laptop screen)."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")
import tkinter.font  # noqa: E402,F401  (tk.font)

from quadruped_gui.gui.timeline_panel import MIN_STRIP  # noqa: E402
from quadruped_gui.outputs.timeline import STRIPS  # noqa: E402
from test_plan_panels import open_plan  # noqa: E402
from test_window import inside_window, pump, running_app  # noqa: E402
from plans import raw, stepped_plan  # noqa: E402


@pytest.fixture
def config_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    return tmp_path


@pytest.fixture
def app(config_dir):
    with running_app("thread", "1346x678+0+0") as a:
        yield a




def plot_heights(panel) -> dict:
    """Each drawn strip's plot height (px), after the figure was drawn at its size."""
    panel.canvas.draw()
    return {name: ax.get_window_extent().height for name, ax in panel.timeline.axes.items()}


def assert_strips_readable(panel, least=MIN_STRIP) -> None:
    heights = plot_heights(panel)
    for name, h in heights.items():
        assert h >= least - 0.5, (name, h, heights)
    for name, ax in panel.timeline.axes.items():  # none emptied by a collapse
        drawn = ax.lines + ax.collections + ax.patches + ax.images
        assert [a for a in drawn if a.get_visible() and not a.get_animated()], name
        y0, y1 = ax.get_ylim()
        assert abs(y1 - y0) > 0, name
    # The figure is the widget's size: the pointer's pixels map to the strips' times.
    assert panel.figure.bbox.height == pytest.approx(panel.widget.winfo_height(), abs=1)


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_adding_every_strip_then_removing_them_never_collapses_one(geometry):
    with running_app("thread", geometry) as app:
        panel = app.timeline_panel
        app.lower.select(1)  # the Timeline tab
        open_plan(app)
        pump(app.root, 0.2)
        names = list(STRIPS)
        shown = list(panel.strips)
        for name in names:  # one by one, as from the menu
            if name not in shown:
                shown.append(name)
                panel.set_strips(shown)
                pump(app.root, 0.2)
                assert_strips_readable(panel)
        assert set(panel.timeline.axes) == set(STRIPS) - {"torque"}  # the seed's plan: no legs
        assert panel.scrolls  # seven strips do not fit: they scroll instead of shrinking
        for name in names[:-1]:
            shown.remove(name)
            panel.set_strips(shown)
            pump(app.root, 0.2)
            assert_strips_readable(panel)
        panel.set_strips(["force", "friction"])
        pump(app.root, 0.2)
        assert_strips_readable(panel)
        open_plan(app)  # a later plan draws its strips too
        assert_strips_readable(panel)


def test_the_strips_scroll_with_the_wheel_when_they_do_not_fit():
    with running_app("thread", "1346x678+0+0") as app:
        panel = app.timeline_panel
        app.lower.select(1)  # the Timeline tab
        open_plan(app)
        panel.set_strips(list(STRIPS))
        pump(app.root, 0.3)
        assert panel.scrolls
        top = panel.scroller.yview()[0]
        panel.widget.event_generate("<Button-5>", x=10, y=10)
        pump(app.root, 0.05)
        assert panel.scroller.yview()[0] > top


def default_plan_view(app):
    app.lower.select(1)
    open_plan(app)
    pump(app.root, 0.3)
    return plot_heights(app.timeline_panel)


def test_at_1366x768_the_default_strips_get_80_px_and_the_3d_canvas_250_px(config_dir):
    with running_app("thread", "1346x678+0+0") as app:  # the window's inside on that screen
        heights = default_plan_view(app)
        assert set(heights) == {"force", "friction"}
        assert min(heights.values()) >= 80, heights
        assert app.view.canvas3d.canvas.winfo_height() >= 250
        assert not app.timeline_panel.scrolls
        # The solve controls and every side tab's label are in view.
        assert inside_window(app, app.solve_panel.start_button)
        assert inside_window(app, app.side) and inside_window(app, app.replay_bar.slider)


def test_at_1024x640_each_strip_shown_gets_60_px(config_dir):
    with running_app("thread", "1024x612+0+0") as app:
        heights = default_plan_view(app)
        assert min(heights.values()) >= 60, heights
        assert app.view.canvas3d.canvas.winfo_height() >= 150
        assert inside_window(app, app.replay_bar.slider) and inside_window(app, app.solve_panel.start_button)


def test_the_pane_sizes_are_remembered_and_view_reset_layout_restores_the_default(config_dir):
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        col, upper = app.view_column, app.upper
        default = (col.sashpos(0), upper.sashpos(0))
        col.sashpos(0, default[0] - 60)
        upper.sashpos(0, default[1] - 80)
        app.lower.select(1)
        pump(app.root, 0.1)
        moved = (col.sashpos(0), upper.sashpos(0))
        assert moved != default
    assert (config_dir / "layout.json").exists()
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        assert (app.view_column.sashpos(0), app.upper.sashpos(0)) == pytest.approx(moved, abs=2)
        assert app.lower.index(app.lower.select()) == 1
        view_menu = app.view_menu
        labels = [view_menu.entrycget(i, "label") if view_menu.type(i) != "separator" else ""
                  for i in range(view_menu.index("end") + 1)]
        view_menu.invoke(labels.index("Reset layout"))
        pump(app.root, 0.2)
        assert (app.view_column.sashpos(0), app.upper.sashpos(0)) == pytest.approx(default, abs=2)
        assert not (config_dir / "layout.json").exists()


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_a_solve_that_did_not_converge_brings_its_report_and_view_anyway_into_view(config_dir, geometry):
    with running_app("thread", geometry) as app:
        report_of_a_solve_that_did_not_converge_in_view(app)


def report_of_a_solve_that_did_not_converge_in_view(app):
    open_plan(app)
    sp = app.solve_panel
    app.side.select(0)
    sp.session.start()
    sp._sent = app.doc.to_dict()
    sp._started_at_load = sp._loads
    sp.handle(("done", raw(stepped_plan(status="max_iter", w0=(0.0, 0.1, 0.0)))))
    app.report_panel.bg.wait(60)
    pump(app.root, 0.3)
    assert app.side.select() == str(app.report_panel.frame)
    rp = app.report_panel
    assert inside_window(app, rp.view_button) and inside_window(app, rp.title_label)
    text = rp.text_widget
    assert text.yview() == pytest.approx((0.0, 1.0)), "the report needs scrolling"
    rp.view_attempt()  # viewed anyway: the report of the motion now replayed, whole too
    app.report_panel.bg.wait(60)
    pump(app.root, 0.3)
    assert "not converged" in rp.title_var.get()
    assert text.yview() == pytest.approx((0.0, 1.0)), "the viewed report needs scrolling"


def assert_replay_bar_and_hint_in_view(app) -> None:
    bar = app.replay_bar.frame
    for w in bar.winfo_children():  # every control: the buttons, slider, time, speed, overlays, loop
        if w.winfo_manager():
            assert inside_window(app, w), (w.winfo_class(), w.winfo_x(), w.winfo_width(), bar.winfo_width())
            assert w.winfo_width() >= min(w.winfo_reqwidth(), 40) - 1, (w.winfo_class(), w.winfo_width())
    hover = app.view.canvas3d.hover
    assert inside_window(app, hover)
    assert hover.winfo_reqwidth() <= hover.winfo_width() + 1, "the hint line is cut"


def test_at_1024x640_the_replay_bar_and_the_hint_line_are_whole_even_after_a_larger_window(config_dir):
    """Pane sizes remembered on a 1366 px screen (a wide side panel) were applied as
    they were at 1024 px: the side panel took ~470 px, the 3D canvas ~160 px, and the
    replay bar's time, the overlays button and the hint line were cut off."""
    with running_app("thread", "1346x678+0+0") as app:
        pump(app.root, 0.3)
        app.upper.sashpos(0, app.upper.sashpos(0) - 40)  # a wider side panel
        pump(app.root, 0.1)
        wide_side = app.upper.winfo_width() - app.upper.sashpos(0)
    assert wide_side >= 500
    with running_app("thread", "1024x612+0+0") as app:
        pump(app.root, 0.3)
        w = app.upper.winfo_width()
        assert w - app.upper.sashpos(0) <= 0.36 * w + 2  # the default for this window, not the remembered one
        heights = default_plan_view(app)
        assert min(heights.values()) >= 60, heights
        assert app.view.canvas3d.canvas.winfo_height() >= 190
        assert_replay_bar_and_hint_in_view(app)


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_the_solve_controls_are_whole(config_dir, geometry):
    """At 1024 px the "cold" box next to START was cut to "c" (the row wider than the
    side panel: pack squeezed its last widget)."""
    with running_app("thread", geometry) as app:
        pump(app.root, 0.3)
        row = app.solve_panel.controls_row
        side = app.side
        for w in row.winfo_children():
            assert inside_window(app, w), w
            assert w.winfo_width() >= w.winfo_reqwidth(), (w.cget("text"), w.winfo_width(), w.winfo_reqwidth())
            assert w.winfo_rootx() + w.winfo_width() <= side.winfo_rootx() + side.winfo_width(), w.cget("text")


def descendants(w):
    for c in w.winfo_children():
        yield c
        yield from descendants(c)


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0", "1004x550+0+0"])
def test_the_motion_form_is_whole_in_the_side_panel(config_dir, geometry):
    """At 1024 px the pose fields' units, the timing rows' "= 16 gait slots (4 per
    cycle)" and the orientation note ran past the side panel's right edge."""
    with running_app("thread", geometry) as app:
        app.side.select(0)
        pump(app.root, 0.3)
        form = app.motion_form.frame
        right = form.winfo_rootx() + form.winfo_width()
        assert form.winfo_width() <= form.master.winfo_width()
        for w in descendants(form):
            if not w.winfo_ismapped() or w.winfo_class() not in ("TLabel", "TEntry", "TCombobox"):
                continue
            what = (w.winfo_class(), w.cget("text") if w.winfo_class() == "TLabel" else "")
            assert w.winfo_rootx() + w.winfo_width() <= right, what
            assert w.winfo_width() >= w.winfo_reqwidth() - 1, (what, w.winfo_width(), w.winfo_reqwidth())


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_every_solver_setting_is_whole_in_the_solver_tab(geometry):
    """At 1024 × 640 two settings a line cut the second ("max iterations 50", "linear solver
    mum"): one a row, every field and box inside the tab, its value's text whole."""
    with running_app("thread", geometry) as app:
        sp = app.solve_panel
        app.side.select(app.side_tabs["Solver"])
        pump(app.root, 0.3)
        tab = app.side_tabs["Solver"]
        right = tab.winfo_rootx() + tab.winfo_width()
        widgets = [f.entry for f in sp.setting_fields.values()] + list(sp.setting_boxes.values()) \
            + list(sp.setting_checks.values())
        assert len(widgets) == 5
        for w in widgets:
            assert w.winfo_ismapped()
            assert w.winfo_rootx() + w.winfo_width() <= right, (w, w.winfo_rootx(), w.winfo_width(), right)
        for f in sp.setting_fields.values():  # the typed value fits its field
            text = f.entry.get()
            assert f.entry.winfo_width() >= tk.font.nametofont("TkTextFont").measure(text), text


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_a_solves_progress_line_wraps_inside_the_side_panel(geometry):
    """At 1024 × 640 "solving… iteration 12 · primal infeasibility … · dual … · 3.2 s" was
    wider than the side panel and its end (the dual infeasibility, the time) cut off."""
    with running_app("thread", geometry) as app:
        sp = app.solve_panel
        sp.progress_var.set("solving… iteration 12 · primal infeasibility 1.23e-02 · dual 4.56e-01 · 13.2 s")
        pump(app.root, 0.3)
        label, side = sp.progress_label, app.side_frame
        assert label.winfo_rootx() + label.winfo_reqwidth() <= side.winfo_rootx() + side.winfo_width()
