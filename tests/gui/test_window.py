"""The real window, driven with event_generate / invoke() on an X display."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App  # noqa: E402
from quadruped_gui.gui.logic import AppState  # noqa: E402
from quadruped_gui.schedule.gait import GaitGrid, Timing, preset_cycle  # noqa: E402
from quadruped_gui.gait_grid import MIN_CELL_WIDTH  # noqa: E402
from quadruped_gui.gui.replay_bar import PAUSE, PLAY  # noqa: E402
from quadruped_gui.app import window_size  # noqa: E402
from quadruped_gui.gui.solve_panel import STALE_TEXT  # noqa: E402
from quadruped_gui.files.scenario import Pose, Scenario, load_scenario  # noqa: E402
from quadruped_gui.scene.scene3d import fitted_view  # noqa: E402
from quadruped_gui.srbd import Model  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))
BUTTON1_MASK, BUTTON3_MASK = 0x100, 0x400


def pump(root, seconds: float = 0.05, until=None, timeout: float = 30.0) -> bool:
    """Run the Tk loop for ``seconds`` or, with ``until``, until it holds (True) or the
    timeout passes (False)."""
    end = time.monotonic() + (timeout if until else seconds)
    while time.monotonic() < end:
        root.update()
        if until is not None and until():
            return True
        time.sleep(0.005)
    return until is None


@contextlib.contextmanager
def running_app(worker_kind, geometry="1500x950+0+0", scenario=None, path=None):
    root = tk.Tk()
    root.geometry(geometry)
    a = App(root, scenario, path, worker_kind=worker_kind)
    a.ask_yes_no_cancel = lambda title, text: False
    a.show_error = lambda title, text: a.errors.append((title, text))
    a.errors = []
    try:
        pump(root, 0.1)
        yield a
    finally:
        if not a._closing:
            root.update_idletasks()
            a.close()


@pytest.fixture
def app():
    with running_app("thread") as a:
        yield a


@pytest.fixture
def process_app():
    with running_app("process") as a:
        yield a


def show_tab(widget) -> None:
    """Select the notebook tab that holds ``widget`` (as a user's click would)."""
    w = widget
    while w.master is not None:
        if w.master.winfo_class() == "TNotebook":
            w.master.select(w)
            break
        w = w.master


def type_in(field, text: str) -> None:
    """Type ``text`` in a field and press Return (it takes the keyboard focus first)."""
    show_tab(field.entry)
    field.var.set(text)
    field.entry.focus_force()
    field.entry.update()
    field.entry.event_generate("<Return>")


def enabled(widget) -> bool:
    return not widget.instate(["disabled"])


def matching_plan(app, duration=1.0, n=21):
    """A synthetic plan solved for the scenario being edited (start → goal in x)."""
    doc = app.doc
    a, b = doc.initial.position, doc.final.position
    t = np.linspace(0.0, duration, n)
    x = np.zeros((n, 25))
    s = t / duration
    for i in range(3):
        x[:, i] = a[i] + s * (b[i] - a[i])
    x[:, 6] = 1.0
    x[:, 13:] = Model().stance(a, (1.0, 0.0, 0.0, 0.0)).ravel()
    contact = np.ones((n, 4), bool)
    contact[n // 2, 0] = False
    sent = doc.to_dict()
    result = {"format": "quadruped-gui/result@1", "name": doc.name, "status": "optimal", "message": "",
              "t": t.tolist(), "x": x.tolist(), "u": np.zeros((n - 1, 12)).tolist(),
              "contact": contact.tolist(), "scenario": sent}
    return doc.set_plan(result, sent)


class SilentWorker:
    """A worker that takes the job and sends nothing (the test feeds the messages)."""

    def start(self, scenario_dict, settings=None):
        self.job = (scenario_dict, settings)

    def poll(self):
        return []

    def cancel(self):
        pass

    def close(self):
        pass


def inside_window(app, widget) -> bool:
    """The widget is mapped and lies wholly inside the window."""
    r = app.root
    if not widget.winfo_ismapped():
        return False
    x0, y0 = r.winfo_rootx(), r.winfo_rooty()
    x, y = widget.winfo_rootx(), widget.winfo_rooty()
    return (x >= x0 and y >= y0 and x + widget.winfo_width() <= x0 + r.winfo_width() + 1
            and y + widget.winfo_height() <= y0 + r.winfo_height() + 1 and widget.winfo_height() > 1)


def test_idle_window_state(app):
    assert app.state is AppState.IDLE
    sp = app.solve_panel
    assert enabled(sp.start_button) and not enabled(sp.cancel_button)
    assert not enabled(app.replay_bar.play_button)
    assert app.root.title() == "untitled — quadruped-gui"
    assert len(app.view.canvas3d.canvas.find_all()) > 30  # axes, terrain, two robots
    assert app.edit_menu.entrycget(0, "state") == "disabled"


# Layout ----------------------------------------------------------------------------------

@pytest.mark.parametrize("size", ["1346x678", "1024x612"])  # as opened on a 1366×768 screen; the least
def test_everything_fits_a_laptop_screen(size):
    """As opened on a 1366×768 screen, and at the smallest size (1024×640 with the menu
    bar): all grid rows, the grid controls, the replay bar and the view's strip show."""
    with running_app("thread", f"{size}+0+0") as app:
        pump(app.root, 0.3)
        gp, rb = app.grid_panel, app.replay_bar
        assert inside_window(app, rb.frame) and inside_window(app, rb.slider)
        assert inside_window(app, gp.canvas) and inside_window(app, gp.new_button)
        last_row_bottom = gp.canvas.winfo_rooty() + gp.cell_centre(3, 0)[1] + 10
        assert last_row_bottom <= app.root.winfo_rooty() + app.root.winfo_height()
        assert inside_window(app, app.solve_panel.start_button)
        assert app.view.canvas3d.canvas.winfo_height() > 150
        # Nothing of the view's strip hides under the side panel.
        right = app.view.frame.winfo_rootx() + app.view.frame.winfo_width()
        for row in (app.view.strip, app.view.camera):
            for w in row.winfo_children():  # none squeezed below its size, none past the edge
                assert w.winfo_width() >= w.winfo_reqwidth() - 1, w
                assert w.winfo_rootx() + w.winfo_width() <= right + 1, w


def test_opens_no_larger_than_the_screen():
    for sw, sh in ((1366, 768), (1024, 640), (1920, 1080), (3840, 2160)):
        w, h = window_size(sw, sh)
        assert w <= sw and h + 28 + 30 <= sh  # with the menu bar and a title bar


# Gait grid -------------------------------------------------------------------------------

def drag(canvas, a, b, button=3):
    mask = BUTTON3_MASK if button == 3 else BUTTON1_MASK
    canvas.event_generate(f"<ButtonPress-{button}>", x=int(a[0]), y=int(a[1]))
    canvas.event_generate("<Motion>", x=int(b[0]), y=int(b[1]), state=mask)
    canvas.event_generate(f"<ButtonRelease-{button}>", x=int(b[0]), y=int(b[1]), state=mask)


def test_right_drag_paints_every_crossed_cell_as_one_undo_step(app):
    gp, doc = app.grid_panel, app.doc
    assert gp.new_grid() and not doc.cells.any()
    # One motion event far along the row: the cells in between are painted too.
    drag(gp.canvas, gp.cell_centre(1, 0), gp.cell_centre(1, 9))
    pump(app.root)
    assert doc.cells[1, :10].all()
    assert not doc.cells[1, 10:].any() and not doc.cells[[0, 2, 3]].any()
    assert gp.cell_fill(1, 3) == "#ffd700"  # LH contact is yellow
    assert app.doc.modified and app.root.title().endswith("* — quadruped-gui")
    assert app.edit_menu.entrycget(0, "label") == "Undo paint"
    app.root.event_generate("<Control-z>")  # the whole drag at once
    pump(app.root)
    assert not doc.cells.any() and gp.cell_fill(1, 3) != "#ffd700"
    app.edit_menu.invoke(0)  # undo "new grid"
    assert (doc.cells[:, :4] == preset_cycle("trot", 4)).all()
    app.root.event_generate("<Control-Z>")  # redo
    assert not doc.cells.any()
    app.root.event_generate("<Control-y>")
    assert doc.cells[1, :10].all()


def test_middle_click_switches_paint_mode_and_left_click_toggles(app):
    gp, doc = app.grid_panel, app.doc
    doc.apply_preset("all C")
    c = gp.canvas
    x, y = gp.cell_centre(0, 2)
    c.event_generate("<ButtonPress-2>", x=int(x), y=int(y))
    pump(app.root)
    assert not gp.paint_contact and "SWING" in gp.mode_var.get()
    drag(c, (x, y), gp.cell_centre(3, 2))  # down a column
    assert not doc.cells[:, 2].any() and doc.cells[:, 3].all()
    assert gp.cell_fill(0, 2) == "#000077"  # swing colours alternate per cycle (4 slots)
    x, y = gp.cell_centre(2, 5)
    c.event_generate("<ButtonPress-1>", x=int(x), y=int(y))
    assert not doc.cells[2, 5] and gp.cell_fill(2, 5) == "#0000ff"


def test_presets_apply_to_one_cycle_or_all_and_the_move_box_says_what_a_cycle_holds(app):
    gp, doc = app.grid_panel, app.doc
    gp.new_grid()
    gp.set_cycle(3)
    assert gp.move_var.get() == "all S"
    gp.move_var.set("walk")
    gp.apply_cycle_button.invoke()
    n = doc.timing.slots_per_cycle
    assert (doc.cells[:, 2 * n:3 * n] == preset_cycle("walk", n)).all()
    assert not doc.cells[:, :2 * n].any()
    gp.set_cycle(1)
    assert gp.move_var.get() == "all S"
    gp.set_cycle(3)
    assert gp.move_var.get() == "walk"
    gp.move_var.set("pace")
    gp.apply_all_button.invoke()
    for c in range(doc.timing.n_cycles):
        assert (doc.cells[:, c * n:(c + 1) * n] == preset_cycle("pace", n)).all()
    x, y = gp.cell_centre(0, 0)
    gp.canvas.event_generate("<ButtonPress-1>", x=int(x), y=int(y))
    gp.set_cycle(1)
    assert gp.move_var.get() == "(custom)"


def test_move_box_shows_the_opened_files_gait(app):
    assert app.open_path(str(ROOT / "examples" / "walk.json"))
    assert app.grid_panel.move_var.get() == "walk"  # not always "trot"


def test_cycle_choice_offers_only_cycles_that_exist(app):
    gp, doc = app.grid_panel, app.doc
    assert gp.units.cget("to") == 4 and gp.units.cget("from") == 1  # 4 cycles
    for _ in range(6):
        gp.units.event_generate("<<Increment>>")
    assert gp.cycle == 4 and gp.units_var.get() == "4"  # stops at 4, does not reset to 1
    doc.set_timing(Timing(20.0, 0.5, 0.25, 0.05))  # 40 cycles
    gp.tens_var.set("4")
    gp._cycle_changed()
    assert gp.cycle == 40 and gp.units.cget("to") == 0 and "of 40" in gp.cycle_var.get()
    gp.tens_var.set("0")
    gp.units_var.set("0")
    gp._cycle_changed()
    assert gp.cycle == 1 and gp.units_var.get() == "1"


def test_new_grid_is_undoable(app):
    before = app.doc.cells.copy()
    app.grid_panel.new_button.invoke()
    assert not app.doc.cells.any()
    app.undo()
    assert (app.doc.cells == before).all()


def test_dense_grid_keeps_clickable_cells_and_scrolls(app):
    app.doc.set_timing(Timing(20.0, 1.0, 0.1, 0.05))  # 200 slots
    pump(app.root)
    gp = app.grid_panel
    assert gp.cell_width >= MIN_CELL_WIDTH
    assert gp.xscroll.winfo_ismapped()
    gp.canvas.xview_moveto(1.0)
    pump(app.root)
    assert gp.canvas.canvasx(0) > 100
    x, y = gp.cell_centre(2, 199)
    gp.canvas.event_generate("<Motion>", x=int(x), y=int(y))
    assert gp.hover_var.get().startswith("RF · slot 200 of 200 (cycle 20) · 19.9–20 s")
    z = gp.cell_width
    gp.set_zoom(gp.zoom * 2)
    assert gp.cell_width == pytest.approx(2 * z)


def test_grid_scrolls_when_the_file_is_given_at_start():
    scn = load_scenario(ROOT / "examples" / "walk.json")
    timing = Timing(20.0, 1.0, 0.1, 0.05)
    scn = Scenario("dense", scn.model, timing, scn.initial, scn.final, scn.grid.retimed(timing))
    with running_app("thread", "1366x740+0+0", scn, None) as app:
        pump(app.root, 0.3)
        gp = app.grid_panel
        assert gp.xscroll.winfo_ismapped()
        gp.xscroll.set(0.0, 0.2)
        gp.canvas.xview_moveto(0.5)
        pump(app.root)
        assert gp.canvas.canvasx(0) > 100
        first, last = gp.xscroll.get()
        assert first > 0.3  # the scrollbar follows the canvas


def test_start_refuses_a_blank_grid_and_a_final_flight(app):
    doc = app.doc
    app.grid_panel.new_grid()
    assert not app.start_solve()
    assert app.state is AppState.IDLE and "no foot is ever in contact" in app.outcome
    doc.apply_preset("trot")
    doc.apply_preset("all S", doc.timing.n_cycles - 1)
    assert not app.start_solve()
    assert app.state is AppState.IDLE and "last gait slot" in app.outcome


def choose(box, value):
    box.set(value)
    box.event_generate("<<ComboboxSelected>>")


def test_changing_timings_offers_dividing_values_and_retimes_the_grid(app):
    mf = app.motion_form
    choose(mf.timing_boxes["total"], "3")
    pump(app.root)
    t = app.doc.timing
    assert t.total_time == 3.0 and abs(t.total_time / t.cycle_period - round(t.total_time / t.cycle_period)) < 1e-9
    offered = [float(v) for v in mf.timing_boxes["cycle"].cget("values")]
    assert all(abs(3.0 / c - round(3.0 / c)) < 1e-9 for c in offered)
    assert app.doc.cells.shape == (4, t.n_slots)
    assert f"{t.n_cycles} cycle" in mf.timing_info["cycle"].get()
    choose(mf.timing_boxes["dt"], "0.01")
    assert app.doc.timing.dt == 0.01 and app.doc.timing.n_knots == 301


def test_shrinking_and_growing_the_total_time_keeps_the_painted_cells(app):
    mf, doc = app.motion_form, app.doc
    doc.apply_preset("walk", 3)  # cycle 4 of 4
    painted = doc.cells.copy()
    choose(mf.timing_boxes["total"], "2")
    assert doc.cells.shape[1] == 8
    choose(mf.timing_boxes["total"], "4")
    assert (doc.cells == painted).all()  # cycles 3–4 come back as they were
    app.undo()
    app.undo()
    assert (doc.cells == painted).all() and doc.timing.total_time == 4.0


# Fields ----------------------------------------------------------------------------------

@pytest.mark.parametrize("key,text,words", [
    ("mass", "-3", "mass: must be positive"),
    ("mass", "heavy", "not a number"),
    ("ixy", "5", "positive definite"),
    ("lz", "0", "body height z: must be positive"),
    ("friction", "", "enter a number"),
])
def test_bad_model_value_is_refused_under_the_form(app, key, text, words):
    mf = app.model_form
    before = app.doc.model
    other = mf.fields["gravity"]
    other.var.set("9.7")  # typed elsewhere, not yet committed: must survive
    f = mf.fields[key]
    old = f.var.get()
    type_in(f, text)
    assert words in mf.messages.get() and f.entry.instate(["invalid"])
    assert f.var.get() == old and app.doc.model == before
    assert other.var.get() == "9.7"


@pytest.mark.parametrize("key,bad,good", [("gravity", "0", "9.81"), ("friction", "0", "1")])
def test_an_error_goes_once_the_value_is_good_again(app, key, bad, good):
    f = app.model_form.fields[key]
    type_in(f, bad)
    assert f.error and app.model_form.messages.get() and f.entry.instate(["invalid"])
    type_in(f, good)  # the value that was there before
    assert f.error == "" and app.model_form.messages.get() == "" and not f.entry.instate(["invalid"])


def test_an_error_message_does_not_move_the_fields(app):
    mf = app.model_form
    show_tab(mf.frame)
    pump(app.root, 0.1)
    def where():  # in the form (the tab may scroll to show the message)
        return {k: (f.entry.winfo_rootx(), f.entry.winfo_rooty() - mf.frame.winfo_rooty())
                for k, f in mf.fields.items()}

    before, height = where(), mf.frame.winfo_reqheight()
    type_in(mf.fields["ixy"], "5")
    pump(app.root, 0.1)
    assert mf.messages.get()
    # Under its field: the field and those above it stay, the form keeps its height.
    keys = list(mf.fields)
    now = where()
    assert all(now[k] == before[k] for k in keys[:keys.index("ixy") + 1])
    assert mf.frame.winfo_reqheight() == height
    # The solver settings' message is shown whole (wrapped within the panel).
    sp = app.solve_panel
    field = sp.setting_fields["max_iter"]
    type_in(field, "-5")
    pump(app.root, 0.1)
    assert "max iterations" in sp.settings_messages.get()  # under the settings, in the Solver tab
    label = sp.settings_messages.label
    assert label.winfo_reqwidth() <= sp.settings_messages.frame.winfo_width() + 2
    assert label.winfo_reqheight() <= sp.settings_messages.frame.winfo_height() + 2


def test_max_iterations_zero_is_accepted_as_in_files(app):
    type_in(app.solve_panel.setting_fields["max_iter"], "0")
    assert app.doc.settings["max_iter"] == 0 and app.solve_panel.settings_messages.get() == ""


def test_good_model_value_and_adjust_inertia_and_default_each_undo(app):
    mf, doc = app.model_form, app.doc
    type_in(mf.fields["mass"], "12")
    assert doc.model.mass == 12.0 and mf.messages.get() == ""
    mf.adjust_button.invoke()
    lx, ly, lz = doc.model.body_size
    assert doc.model.inertia[0][0] == pytest.approx(12 * (ly ** 2 + lz ** 2) / 12)
    assert float(mf.fields["ixx"].var.get()) == pytest.approx(doc.model.inertia[0][0], rel=1e-5)
    mf.default_model()
    assert doc.model == Model()
    app.undo()
    assert doc.model.mass == 12.0 and doc.model.inertia[0][0] == pytest.approx(12 * (ly ** 2 + lz ** 2) / 12)
    app.undo()
    assert doc.model.inertia == Model().inertia and mf.fields["mass"].var.get() == "12"
    app.undo()
    assert doc.model == Model() and mf.fields["mass"].var.get() == "30.4214"


def test_mass_is_shown_rounded_and_kept_full(app, tmp_path):
    mf = app.model_form
    assert mf.fields["mass"].var.get() == "30.4214"
    type_in(mf.fields["mass"], "30.4214")  # committing the shown text changes nothing
    type_in(mf.fields["gravity"], "9.8")  # another field: the mass keeps its full value
    assert app.doc.model.mass == Model().mass
    p = tmp_path / "m.json"
    assert app.save_to(str(p))
    assert json.loads(p.read_text())["model"]["mass"] == Model().mass


def test_pose_preview_follows_typing_and_bad_pose_is_refused(app):
    mf, doc, cv = app.motion_form, app.doc, app.view.canvas3d
    f = mf.fields["initial.px"]
    f.var.set("2.5")  # typing, not committed yet
    pump(app.root)
    assert cv.robots[-1].position[0] == pytest.approx(2.5)
    assert doc.initial.position[0] == 1.0
    type_in(f, "2.5")
    assert doc.initial.position[0] == 2.5
    z = mf.fields["final.pz"]
    type_in(z, "-0.1")
    assert "above the ground" in mf.messages.get() and doc.final.position[2] == 0.42
    type_in(mf.fields["final.ez"], "45")
    assert doc.final.euler_zyx_deg[0] == 45.0
    app.undo()
    assert doc.final.euler_zyx_deg[0] == 0.0 and mf.fields["final.ez"].var.get() == "0"


def test_axis_range_is_validated(app):
    v = app.view
    v.range_vars[0].set("500")
    v.ranges_changed()
    assert "at most 100" in v.range_error.get()
    assert v.canvas3d.ranges[0] == 5.0 and v.range_vars[0].get() == "5"
    v.range_vars[0].set("20")
    v.ranges_changed()
    assert v.canvas3d.ranges[0] == 20.0 and v.range_error.get() == ""


def test_axis_ranges_shrink_when_a_smaller_scenario_is_opened(app):
    assert app.open_path(str(ROOT / "examples" / "trot_run.json"))  # goal at x = 6
    assert app.view.canvas3d.ranges[0] == 10.0
    assert app.open_path(str(ROOT / "examples" / "pace.json"))  # all within 5 m
    assert app.view.canvas3d.ranges == (5.0, 5.0, 5.0)


# Canvas ----------------------------------------------------------------------------------

def test_canvas_mouse_rotate_pan_zoom_reset_and_hover(app):
    cv = app.view.canvas3d
    c = cv.canvas
    pump(app.root)
    v0 = cv.view
    c.event_generate("<ButtonPress-1>", x=300, y=200)
    c.event_generate("<Motion>", x=340, y=210, state=BUTTON1_MASK)
    assert cv.view.azimuth != v0.azimuth and cv.view.elevation != v0.elevation
    v1 = cv.view
    c.event_generate("<ButtonPress-3>", x=300, y=200)
    c.event_generate("<Motion>", x=320, y=230, state=BUTTON3_MASK)
    assert cv.view.pan == pytest.approx((v1.pan[0] + 20, v1.pan[1] + 30))
    z = cv.view.zoom
    c.event_generate("<Button-4>", x=300, y=200)
    assert cv.view.zoom > z
    c.event_generate("<Button-5>", x=300, y=200)
    c.event_generate("<Button-5>", x=300, y=200)
    assert cv.view.zoom < z
    for _ in range(2):  # a double right-click
        c.event_generate("<ButtonPress-3>", x=300, y=200)
        c.event_generate("<ButtonRelease-3>", x=300, y=200)
    fresh = fitted_view(cv.ranges, *cv._canvas_size())
    assert cv.view.azimuth == fresh.azimuth and cv.view.zoom == pytest.approx(fresh.zoom)
    assert cv.view.pan == pytest.approx(fresh.pan)
    cv.draw()
    foot = np.asarray(cv.robots[-1].feet[0])
    x, y = cv.screen_of(foot)
    c.event_generate("<Motion>", x=int(round(x)), y=int(round(y)))
    text = cv.hover_var.get()
    assert "LF foot" in text and f"{foot[0]:.3f}" in text


def test_camera_presets_fit_and_follow(app):
    v, cv = app.view, app.view.canvas3d
    v.look_from("top")
    assert cv.view.elevation == 90.0
    v.look_from("front")
    assert (cv.view.azimuth, cv.view.elevation) == (0.0, 0.0)
    v.look_from("3D")
    zoom_world = cv.view.zoom
    v.fit()
    cv.draw()
    assert cv.view.zoom > 1.5 * zoom_world  # the robots fill more of the view than the world box
    w, h = cv._canvas_size()
    for robot in cv.robots:
        x, y = cv.screen_of(robot.position)
        assert 0 < x < w and 0 < y < h
    matching_plan(app)
    v.follow_var.set(True)
    app.replay_bar.seek(0.5)
    pos = app.doc.plan.trajectory.sample(0.5)[0]
    x, y = cv.screen_of(pos)
    assert x == pytest.approx(w / 2, abs=1) and y == pytest.approx(h / 2, abs=1)


def test_visibility_toggles(app):
    v, cv = app.view, app.view.canvas3d
    n_all = len(cv.canvas.find_all())
    v.axes_var.set(False)
    v.visibility_changed()
    cv.draw()
    n_no_axes = len(cv.canvas.find_all())
    assert n_no_axes < n_all
    v.robot_var.set(False)
    v.visibility_changed()
    cv.draw()
    assert len(cv.canvas.find_all()) == 0


def test_canvas_stacks_items_far_to_near(app):
    cv = app.view.canvas3d
    for dx, dy in ((123, 17), (-300, -40), (40, 90)):
        cv.set_view(cv.view.rotated(dx, dy))
        cv.draw()
        drawn = set(cv._order)
        stack = [i for i in cv.canvas.find_all() if i in drawn]
        assert stack == cv._order


# Files -----------------------------------------------------------------------------------

@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_opens_every_example_without_change(app, path):
    assert app.open_path(str(path)), app.errors
    expected = load_scenario(path).to_dict()
    if "solver" in expected:  # (the document keeps every setting of a file that has a solver object)
        from quadruped_gui.files.solver_settings import full_settings
        expected["solver"] = full_settings(expected["solver"])
    assert app.doc.to_dict() == expected
    assert not app.doc.modified
    assert app.root.title() == f"{path.name} — quadruped-gui"


def test_open_bad_file_shows_message_and_keeps_scenario(app, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "quadruped-gui/scenario@1", "timing": {"total_time": 2}}))
    before = app.doc.to_dict()
    assert not app.open_path(str(bad))
    assert app.errors and "timing" in app.errors[-1][1]
    assert app.doc.to_dict() == before


def test_open_file_with_an_unknown_key_or_a_newer_format_shows_the_cli_message(app, tmp_path):
    d = json.loads((ROOT / "examples" / "walk.json").read_text())
    d["final"]["positon"] = [2, 1, 0.42]
    bad = tmp_path / "typo.json"
    bad.write_text(json.dumps(d))
    before = app.doc.to_dict()
    assert not app.open_path(str(bad))
    assert app.errors[-1][1] == f"{bad}: final.positon: unknown key (did you mean final.position?)"
    assert app.doc.to_dict() == before
    newer = tmp_path / "newer.json"
    newer.write_text(json.dumps({**d, "format": "quadruped-gui/scenario@2"}))
    assert not app.open_path(str(newer))
    assert "written by a newer quadruped-gui" in app.errors[-1][1] and app.doc.to_dict() == before
    result = tmp_path / "typo.result.json"
    result.write_text(json.dumps({"format": "quadruped-gui/result@1", "statuss": "optimal"}))
    assert not app.open_result(str(result))
    assert app.errors[-1][1] == f"{result}: statuss: unknown key (did you mean status?)"
    assert app.doc.to_dict() == before and app.doc.plan is None


def test_a_result_opened_then_saved_opens_again(app, tmp_path):
    from plans import stepped_plan
    from quadruped_gui.files.results import file_dict

    first = tmp_path / "a.result.json"
    first.write_text(json.dumps(file_dict(stepped_plan())))
    assert app.open_result(str(first)), app.errors
    second = tmp_path / "b.result.json"
    assert app.save_result(str(second))
    assert json.loads(second.read_text()) == json.loads(first.read_text())
    assert app.open_result(str(second)), app.errors


def test_save_and_reopen_round_trip_and_modified_mark(app, tmp_path):
    type_in(app.motion_form.fields["final.px"], "3.5")
    assert app.doc.modified
    path = tmp_path / "mine.json"
    assert app.save_to(str(path))
    assert not app.doc.modified and app.root.title() == "mine.json — quadruped-gui"
    assert load_scenario(path).final.position[0] == 3.5
    asked = []
    app.ask_save_path = lambda title, initial, filetypes: asked.append(filetypes) or str(tmp_path / "o.json")
    app.root.event_generate("<Control-S>")  # save as
    assert (tmp_path / "o.json").exists() and asked[0][0][0] == "Scenario files"


def test_solver_settings_are_opened_and_saved_with_the_scenario(app, tmp_path):
    d = json.loads(Path(EXAMPLES[0]).read_text())
    d["solver"] = {"hessian": "limited-memory", "max_iter": 80}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    assert app.open_path(str(p))
    sp = app.solve_panel
    assert sp.setting_vars["hessian"].get() == "limited-memory"
    assert sp.setting_fields["max_iter"].committed == "80"
    assert not app.doc.modified
    choose(sp.setting_boxes["hessian"], "exact")
    pump(app.root)
    assert app.doc.modified and app.root.title().startswith("s.json *")
    assert app.save()
    assert json.loads(p.read_text())["solver"] == {"hessian": "exact", "max_iter": 80, "transcription": "euler", "linear_solver": "mumps",
                                                   "joint_limits": False}


def test_quit_with_unsaved_changes_asks(app):
    type_in(app.model_form.fields["mass"], "20")
    asked = []
    app.ask_yes_no_cancel = lambda title, text: asked.append(text) or None  # Cancel
    app.quit()
    assert asked and not app._closing and app.root.winfo_exists()
    app.ask_yes_no_cancel = lambda title, text: False  # don't save
    app.quit()
    assert app._closing


def test_recent_files_are_remembered(app, config_dir):
    path = ROOT / "examples" / "run.json"
    assert app.open_path(str(path))
    app._fill_recent()
    assert app.recent_menu.entrycget(0, "label").startswith("run.json")
    stored = json.loads((config_dir / "recent.json").read_text())
    assert stored["files"][0] == {"kind": "scenario", "path": str(path.resolve())}
    app.new_scenario()
    app.recent_menu.invoke(0)
    assert app.doc.path == str(path.resolve())


def test_help_lists_the_keys_and_the_menus_show_them(app):
    app.show_help()
    pump(app.root)
    text = app.help_window.winfo_children()[0].get("1.0", "end")
    for key in ("F5", "Esc", "Space", "← / →", "Home / End", "Ctrl+Z", "right drag"):
        assert key in text
    app.help_window.destroy()
    assert app.solve_menu.entrycget(0, "accelerator") == "F5"
    assert app.replay_menu.entrycget(0, "accelerator") == "Space"


# The plan and the replay -----------------------------------------------------------------

def test_a_plan_does_not_outlive_its_scenario(app):
    plan = matching_plan(app)
    rb = app.replay_bar
    assert enabled(rb.play_button) and app.view.canvas3d.path is not None
    assert app.open_path(str(ROOT / "examples" / "walk.json"))
    assert app.doc.plan is None and not enabled(rb.play_button) and app.view.canvas3d.path is None
    assert app.outcome == "" and rb.label_var.get() == "t = –"
    assert app.file_menu.entrycget("Save result…", "state") == "disabled"
    matching_plan(app)
    app.new_scenario()
    assert app.doc.plan is None and app.view.canvas3d.path is None
    assert plan is not app.doc.plan


def test_an_edited_scenario_shows_its_plan_out_of_date(app):
    matching_plan(app)
    rb, cv = app.replay_bar, app.view.canvas3d
    rb.stop()
    assert cv.path_current and app.solve_panel.stale_var.get() == ""
    type_in(app.motion_form.fields["final.px"], "3")
    pump(app.root)
    assert cv.path is not None and not cv.path_current  # greyed
    assert app.solve_panel.stale_var.get() == STALE_TEXT
    assert not enabled(rb.play_button)
    rb.play()
    assert not rb.playing  # never replayed as if it were current
    app.undo()
    pump(app.root)
    assert cv.path_current and enabled(rb.play_button) and app.solve_panel.stale_var.get() == ""


def test_replay_runs_in_real_time_slider_and_keys(app):
    matching_plan(app, 1.0)
    rb = app.replay_bar
    assert rb.play_button.cget("text") == PLAY  # a fresh plan is paused, not "resume"
    rb.set_speed("fast")
    rb.play(from_start=True)
    assert rb.play_button.cget("text") == PAUSE
    t0 = time.perf_counter()
    assert pump(app.root, until=lambda: not rb.playing, timeout=5)
    wall = time.perf_counter() - t0
    # 1 s at 2× cannot end before 0.5 s of wall time; how close it comes to 0.5 s is
    # measured by benchmarks/bench_gui.py (here only: it is not stalled).
    assert 0.45 < wall < 3.0 and rb.stats["frames"] >= 10
    assert "1.00 / 1.00" in rb.label_var.get() and rb.play_button.cget("text") == PLAY
    rb.seek(0.5)
    assert app.view.canvas3d.robots[0].position[0] == pytest.approx(1.5)
    assert "0.50" in rb.label_var.get()
    assert app.grid_panel.canvas.itemcget(app.grid_panel._playhead, "state") == "normal"
    app.root.focus_force()
    app.view.canvas3d.canvas.focus_force()
    pump(app.root)
    for key, expected in (("<Right>", 0.55), ("<Left>", 0.5), ("<End>", 1.0), ("<Home>", 0.0)):
        app.view.canvas3d.canvas.event_generate(key)
        assert rb.clock.time() == pytest.approx(expected), key
    app.view.canvas3d.canvas.event_generate("<space>")
    assert rb.playing
    app.view.canvas3d.canvas.event_generate("<space>")
    assert not rb.playing


def test_space_in_a_field_types_a_space(app):
    matching_plan(app)
    f = app.motion_form.fields["final.px"]
    show_tab(f.entry)
    f.entry.focus_force()
    pump(app.root)
    f.entry.event_generate("<space>")
    assert not app.replay_bar.playing


def test_loop_replay_starts_again(app):
    matching_plan(app, 0.2, 5)
    rb = app.replay_bar
    rb.loop_var.set(True)
    rb.set_speed("very fast")
    rb.play(from_start=True)
    pump(app.root, 0.5)
    assert rb.playing
    rb.loop_var.set(False)
    assert pump(app.root, until=lambda: not rb.playing, timeout=5)


def test_slider_trough_click_jumps_there_without_repeating(app):
    matching_plan(app, 10.0, 101)
    rb = app.replay_bar
    pump(app.root, 0.2)
    s = rb.slider
    x = int(s.winfo_width() * 0.75)
    y = s.winfo_height() // 2
    want = float(s.get(x, y))
    s.event_generate("<ButtonPress-1>", x=x, y=y)
    pump(app.root, 0.8)  # Tk's own binding would step ±1 s and repeat meanwhile
    assert rb.clock.time() == pytest.approx(want, abs=1e-6) and 6.0 < want < 9.0
    s.event_generate("<ButtonRelease-1>", x=x, y=y)


def test_a_click_on_the_grid_ruler_replays_from_there(app):
    matching_plan(app, 4.0, 81)  # the default scenario lasts 4 s
    gp = app.grid_panel
    x = gp.x_of_time(2.0) - gp.canvas.canvasx(0)
    gp.canvas.event_generate("<ButtonPress-1>", x=int(round(x)), y=5)
    assert app.replay_bar.clock.time() == pytest.approx(2.0, abs=0.05)
    coords = gp.canvas.coords(gp._playhead)
    assert coords[0] == pytest.approx(gp.x_of_time(app.replay_bar.clock.time()))


def test_a_failed_solve_keeps_the_previous_plan_and_one_time_is_shown(app):
    plan = matching_plan(app)
    sp = app.solve_panel
    sp.session.start()
    sp.handle(("iter", 3, 1e-2, 1e-1))
    sp.handle(("done", {"status": "infeasible", "iterations": 7, "message": "", "solve_seconds": 1.25,
                        "violations": {"dynamics": 0.3, "no_slip": 0.01}}))
    assert app.state is AppState.DONE and app.doc.plan is plan
    assert "No feasible motion" in app.outcome and "dynamics" in app.outcome
    assert "previous plan is kept" in app.outcome
    assert enabled(sp.start_button) and not enabled(sp.cancel_button)
    # A converged solve: one time for one solve (the solver's), not two different ones.
    sp.session.start()
    sp.handle(("iter", 1, 1e-2, 1e-1))
    time.sleep(0.05)
    sp.handle(("done", dict(plan.result, solve_seconds=0.4)))
    shown = sp.progress_var.get() + " " + app.outcome
    assert re.findall(r"\d+(?:\.\d+)? s\b", shown) == ["0.40 s"], shown


def test_a_plan_that_arrives_after_another_scenario_was_opened_is_not_kept(app):
    sp = app.solve_panel
    sp.worker = SilentWorker()
    assert app.start_solve()
    sent = app.doc.to_dict()
    app.load(load_scenario(ROOT / "examples" / "walk.json"), None)
    result = dict(matching_plan(app).result, scenario=sent)
    app.doc.clear_plan()
    sp.handle(("done", result))
    assert app.doc.plan is None and "not kept" in app.outcome


def test_save_result_dialog_offers_result_files(app, tmp_path):
    matching_plan(app)
    asked = []
    app.ask_save_path = lambda title, initial, filetypes: asked.append((title, initial, filetypes)) or ""
    app.save_result_dialog()
    title, initial, filetypes = asked[0]
    assert title == "Save result" and initial.endswith(".result.json")
    assert filetypes[0] == ("Result files", "*.result.json")


def test_show_model_lists_the_model(app):
    app.model_form.show_model()
    pump(app.root)
    text = app.model_form.model_window.winfo_children()[0].get("1.0", "end")
    assert "mass 30.4214 kg" in text and "LF" in text and "box x" in text
    app.model_form.model_window.destroy()


def test_open_result_rejects_a_bad_file(app, tmp_path):
    bad = tmp_path / "bad.result.json"
    bad.write_text("{\"format\": \"quadruped-gui/result@1\"}")
    assert not app.open_result(str(bad))
    assert app.errors and app.doc.plan is None


# The real solver -------------------------------------------------------------------------

@pytest.mark.slow
def test_start_small_solve_then_replay_and_open_the_result(process_app, tmp_path):
    app = process_app
    assert app.open_path(str(ROOT / "examples" / "jump.json"))
    assert app.start_solve()
    sp = app.solve_panel
    assert app.state is AppState.SOLVING
    assert not enabled(sp.start_button) and enabled(sp.cancel_button)
    # The window stays usable meanwhile: edit a field and rotate the view.
    type_in(app.motion_form.fields["final.px"], "3.1")
    app.view.canvas3d.set_view(app.view.canvas3d.view.rotated(30, 0))
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=90)
    assert app.doc.plan is not None, app.outcome
    assert app.outcome.startswith("Converged"), app.outcome
    assert app.doc.plan.result["scenario"]["final"]["position"][0] == 3.0  # as solved
    assert not app.doc.plan_current  # the goal was edited meanwhile
    app.undo()
    assert app.doc.plan_current
    out = tmp_path / "jump.result.json"
    assert app.save_result(str(out))
    saved = json.loads(out.read_text())
    assert saved["format"] == "quadruped-gui/result@1" and saved["status"] == "optimal"
    first = app.doc.plan
    app.new_scenario()
    assert app.open_result(str(out)), app.errors
    assert app.doc.plan is not first and np.allclose(app.doc.plan.trajectory.x, first.trajectory.x)
    assert app.doc.to_dict()["final"] == saved["scenario"]["final"]  # its scenario is in the editor
    assert app.doc.plan_current and not app.doc.modified
    # The opened plan's RK4 check runs in a thread (timeline, report); let it end first,
    # so the 0.4 s replay below does not share the GIL with it.
    for bg in (app.timeline_panel.bg, app.report_panel.bg):
        assert bg.wait(120), "a background job did not finish"
    rb = app.replay_bar
    rb.set_speed("very fast")
    rb.play(from_start=True)
    assert pump(app.root, until=lambda: not rb.playing, timeout=10)
    assert rb.stats["frames"] > 5
    assert all(app.view.canvas3d.robots[0].contact)  # jump ends on all four feet


@pytest.mark.slow
def test_cancel_long_solve_and_close_during_solve(process_app):
    app = process_app
    timing = Timing(10.0, 1.0, 0.5, 0.01)
    grid = GaitGrid.from_presets(timing, ["trot"] * 10)
    app.load(Scenario("long trot", Model(), timing, Pose((1, 1, 0.42)), Pose((3, 1, 0.42)), grid), None)
    assert app.start_solve()
    assert pump(app.root, until=lambda: app.solve_panel.session.iteration >= 1, timeout=90)
    t0 = time.perf_counter()
    app.solve_panel.cancel_button.invoke()
    assert app.state is AppState.CANCELLING and not enabled(app.solve_panel.cancel_button)
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=10)
    # Far sooner than the solve would end; the 1 s target is measured by bench_gui.py.
    assert time.perf_counter() - t0 < 3.0
    assert app.outcome.startswith("Cancelled")
    assert app.doc.plan is None  # nothing replaced
    assert app.start_solve()
    pump(app.root, 0.5)
    proc = app.worker._proc
    assert proc is not None and proc.is_alive()
    app.close()
    assert not proc.is_alive()


def _window_of(pid: int, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        out = subprocess.run(["xdotool", "search", "--pid", str(pid), "--name", "quadruped-gui"],
                             capture_output=True, text=True).stdout
        if out.strip():
            return True
        time.sleep(0.2)
    return False


@pytest.mark.skipif(not any(os.access(os.path.join(p, "xdotool"), os.X_OK)
                            for p in os.environ.get("PATH", "").split(os.pathsep)),
                    reason="needs xdotool to see the window")
def test_sigterm_closes_an_idle_window(tmp_path):
    env = dict(os.environ, QUADRUPED_GUI_CONFIG_DIR=str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-m", "quadruped_gui", "--worker", "thread"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert _window_of(proc.pid, 60), "the window did not appear"
        time.sleep(1.0)  # idle: no events reach it
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_file_import_robot_writes_the_robot_file_and_switches_the_model_undoably(app, tmp_path):
    import shutil
    scenario = tmp_path / "walk.json"
    shutil.copy(ROOT / "examples" / "walk.json", scenario)
    assert app.open_path(str(scenario))
    (tmp_path / "robots").mkdir()
    source = ROOT / "tests" / "data" / "toy_quadruped.xml"
    asked = []
    app.ask_open_path = lambda title, filetypes: asked.append((title, filetypes)) or str(source)
    app.ask_robot_path = lambda initial, folder: asked.append((initial, folder)) or str(tmp_path / "robots" / "toy.json")
    app.import_robot_dialog()
    assert asked[0][0].startswith("Import robot") and asked[1] == ("toy_quadruped.json", str(tmp_path))
    assert (tmp_path / "robots" / "toy.json").exists()
    model = app.doc.model
    assert model.robot is not None and model.robot.ref == "robots/toy.json" and model.mass == pytest.approx(15.2)
    assert app.doc.to_dict()["model"]["robot"] == "robots/toy.json"
    assert app.outcome.startswith("Imported toy_quadruped (15.20 kg"), app.outcome
    app.undo()
    assert app.doc.model.robot is None


def test_file_import_robot_shows_a_refusal(app, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    assert not app.import_robot(str(bad), str(tmp_path / "bad.json"))
    assert app.errors and "malformed XML" in str(app.errors[-1])
    assert not (tmp_path / "bad.json").exists() and app.doc.model.robot is None
