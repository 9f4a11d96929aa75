"""The real window, driven with event_generate / invoke() on an X display."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App  # noqa: E402
from quadruped_gui.app_logic import AppState, Trajectory  # noqa: E402
from quadruped_gui.scene3d import fitted_view  # noqa: E402
from quadruped_gui.gait import GaitGrid, Timing, preset_cycle  # noqa: E402
from quadruped_gui.scenario import Pose, Scenario, load_scenario  # noqa: E402
from quadruped_gui.srbd import Model  # noqa: E402

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.json"))
BUTTON3_MASK = 0x400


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


def _running_app(worker_kind):
    root = tk.Tk()
    root.geometry("1500x950+0+0")
    a = App(root, worker_kind=worker_kind)
    a.ask_yes_no_cancel = lambda title, text: False
    a.show_error = lambda title, text: a.errors.append((title, text))
    a.errors = []
    pump(root, 0.1)
    yield a
    if not a._closing:
        root.update_idletasks()
        a.close()


@pytest.fixture
def app():
    yield from _running_app("thread")


@pytest.fixture
def process_app():
    yield from _running_app("process")


def press_return(field) -> None:
    """Type Return in a field (it takes the keyboard focus first, as a user's click would)."""
    w = field.entry
    while w.master is not None:  # show the notebook tab that holds it
        if w.master.winfo_class() == "TNotebook":
            w.master.select(w)
            break
        w = w.master
    field.entry.focus_force()
    field.entry.update()
    field.entry.event_generate("<Return>")


def enabled(button) -> bool:
    return not button.instate(["disabled"])


def test_idle_window_state(app):
    assert app.state is AppState.IDLE
    assert enabled(app.start_button) and not enabled(app.cancel_button)
    assert not enabled(app.show_button)
    assert app.root.title() == "untitled — quadruped-gui"
    assert len(app.canvas3d.canvas.find_all()) > 30  # axes, terrain, two robots


# Gait grid -----------------------------------------------------------------------------

def test_right_drag_paints_every_crossed_cell(app):
    ed = app.grid_editor
    ed.confirm = lambda title, text: True
    assert ed.new_grid() and ed.grid.is_blank()
    c = ed.canvas
    x0, y0 = ed.cell_centre(1, 0)
    x1, y1 = ed.cell_centre(1, 9)
    c.event_generate("<ButtonPress-3>", x=int(x0), y=int(y0))
    # One motion event far along the row: the cells in between are painted too.
    c.event_generate("<Motion>", x=int(x1), y=int(y1), state=BUTTON3_MASK)
    c.event_generate("<ButtonRelease-3>", x=int(x1), y=int(y1), state=BUTTON3_MASK)
    pump(app.root)
    assert ed.grid.cells[1, :10].all()
    assert not ed.grid.cells[1, 10:].any() and not ed.grid.cells[[0, 2, 3]].any()
    assert ed.cell_fill(1, 3) == "#ffd700"  # LH contact is yellow
    assert app.modified and app.root.title().endswith("* — quadruped-gui")


def test_middle_click_switches_paint_mode_and_left_click_toggles(app):
    ed = app.grid_editor
    ed.grid.apply_preset("all C")
    ed.refresh()
    c = ed.canvas
    x, y = ed.cell_centre(0, 2)
    c.event_generate("<ButtonPress-2>", x=int(x), y=int(y))
    pump(app.root)
    assert not ed.paint_contact and "SWING" in ed.mode_var.get()
    x1, y1 = ed.cell_centre(3, 2)
    c.event_generate("<ButtonPress-3>", x=int(x), y=int(y))
    c.event_generate("<Motion>", x=int(x1), y=int(y1), state=BUTTON3_MASK)  # down a column
    c.event_generate("<ButtonRelease-3>", x=int(x1), y=int(y1), state=BUTTON3_MASK)
    assert not ed.grid.cells[:, 2].any() and ed.grid.cells[:, 3].all()
    # Swing colours alternate per cycle (4 slots per cycle here).
    assert ed.cell_fill(0, 2) == "#000077"
    x, y = ed.cell_centre(2, 5)
    c.event_generate("<ButtonPress-1>", x=int(x), y=int(y))
    assert not ed.grid.cells[2, 5]
    assert ed.cell_fill(2, 5) == "#0000ff"


def test_presets_apply_to_one_cycle_or_all(app):
    ed = app.grid_editor
    ed.confirm = lambda title, text: True
    ed.new_grid()
    ed.set_cycle(3)
    ed.move_var.set("walk")
    ed.apply_cycle_button.invoke()
    n = app.timing.slots_per_cycle
    assert (ed.grid.cells[:, 2 * n:3 * n] == preset_cycle("walk", n)).all()
    assert not ed.grid.cells[:, :2 * n].any()
    ed.move_var.set("pace")
    ed.apply_all_button.invoke()
    for c in range(app.timing.n_cycles):
        assert (ed.grid.cells[:, c * n:(c + 1) * n] == preset_cycle("pace", n)).all()


def test_cycle_choice_is_limited_to_the_cycle_count(app):
    app.set_timing(Timing(20.0, 0.5, 0.25, 0.05))  # 40 cycles
    ed = app.grid_editor
    ed.tens_var.set("7")
    ed.units_var.set("9")
    ed._cycle_changed()
    assert ed.cycle == 40 and "of 40" in ed.cycle_var.get()
    ed.tens_var.set("0")
    ed.units_var.set("0")
    ed._cycle_changed()
    assert ed.cycle == 1


def test_new_grid_asks_before_discarding(app):
    ed = app.grid_editor
    asked = []
    ed.confirm = lambda title, text: asked.append(text) or False
    assert not ed.new_grid()
    assert asked and not ed.grid.is_blank()


def test_start_refuses_a_blank_grid_and_a_final_flight(app):
    ed = app.grid_editor
    ed.confirm = lambda title, text: True
    assert ed.new_grid()
    assert not app.start_solve()
    assert app.state is AppState.IDLE and "no foot is ever in contact" in app.outcome_var.get()
    ed.grid.apply_preset("trot")
    ed.grid.apply_preset("all S", cycle=ed.grid.timing.n_cycles - 1)
    ed.refresh()
    assert not app.start_solve()
    assert app.state is AppState.IDLE and "last gait slot" in app.outcome_var.get()


def test_changing_timings_offers_dividing_values_and_retimes_the_grid(app):
    app.timing_vars["total"].set("3")
    app.timing_boxes["total"].event_generate("<<ComboboxSelected>>")
    pump(app.root)
    t = app.timing
    assert t.total_time == 3.0 and abs(t.total_time / t.cycle_period - round(t.total_time / t.cycle_period)) < 1e-9
    offered = [float(v) for v in app.timing_boxes["cycle"].cget("values")]
    assert all(abs(3.0 / c - round(3.0 / c)) < 1e-9 for c in offered)
    assert app.grid_editor.grid.cells.shape == (4, t.n_slots)
    assert f"{t.n_cycles} cycle" in app.timing_info["cycle"].get()
    app.timing_vars["dt"].set("0.01")
    app.timing_boxes["dt"].event_generate("<<ComboboxSelected>>")
    assert app.timing.dt == 0.01 and app.timing.n_knots == 301


# Fields --------------------------------------------------------------------------------

@pytest.mark.parametrize("key,text,words", [
    ("mass", "-3", "positive"),
    ("mass", "heavy", "not a number"),
    ("ixy", "5", "positive definite"),
    ("lz", "0", "positive"),
    ("friction", "", "enter a number"),
])
def test_bad_model_value_is_refused_next_to_the_field(app, key, text, words):
    before = app.model
    other = app.fields["gravity"]
    other.var.set("9.7")  # typed elsewhere, not yet committed: must survive
    f = app.fields[key]
    old = f.var.get()
    f.var.set(text)
    press_return(f)
    assert words in f.error_var.get()
    assert f.var.get() == old and app.model == before
    assert other.var.get() == "9.7"


def test_good_model_value_and_adjust_inertia_and_default(app):
    f = app.fields["mass"]
    f.var.set("12")
    press_return(f)
    assert app.model.mass == 12.0 and f.error_var.get() == ""
    app.adjust_inertia()
    lx, ly, lz = app.model.body_size
    assert app.model.inertia[0][0] == pytest.approx(12 * (ly ** 2 + lz ** 2) / 12)
    assert float(app.fields["ixx"].var.get()) == pytest.approx(app.model.inertia[0][0])
    app.default_model()
    assert app.model == Model()


def test_pose_preview_follows_typing_and_bad_pose_is_refused(app):
    f = app.fields["initial.px"]
    f.var.set("2.5")  # typing, not committed yet
    pump(app.root)
    assert app.canvas3d.robots[-1].position[0] == pytest.approx(2.5)
    assert app.initial.position[0] == 1.0
    press_return(f)
    assert app.initial.position[0] == 2.5
    z = app.fields["final.pz"]
    z.var.set("-0.1")
    press_return(z)
    assert "above the ground" in z.error_var.get() and app.final.position[2] == 0.42
    yaw = app.fields["final.ez"]
    yaw.var.set("45")
    press_return(yaw)
    assert app.final.euler_zyx_deg[0] == 45.0


def test_axis_range_is_validated(app):
    app.range_vars[0].set("500")
    app._ranges_changed()
    assert "at most 100" in app.range_error.get()
    assert app.canvas3d.ranges[0] == 5.0 and app.range_vars[0].get() == "5"
    app.range_vars[0].set("20")
    app._ranges_changed()
    assert app.canvas3d.ranges[0] == 20.0 and app.range_error.get() == ""


# Canvas --------------------------------------------------------------------------------

def test_canvas_mouse_rotate_pan_zoom_reset_and_hover(app):
    cv = app.canvas3d
    c = cv.canvas
    pump(app.root)
    v0 = cv.view
    c.event_generate("<ButtonPress-1>", x=300, y=300)
    c.event_generate("<Motion>", x=340, y=310, state=0x100)
    assert cv.view.azimuth != v0.azimuth and cv.view.elevation != v0.elevation
    v1 = cv.view
    c.event_generate("<ButtonPress-3>", x=300, y=300)
    c.event_generate("<Motion>", x=320, y=330, state=BUTTON3_MASK)
    assert cv.view.pan == pytest.approx((v1.pan[0] + 20, v1.pan[1] + 30))
    z = cv.view.zoom
    c.event_generate("<Button-4>", x=300, y=300)
    assert cv.view.zoom > z
    c.event_generate("<Button-5>", x=300, y=300)
    c.event_generate("<Button-5>", x=300, y=300)
    assert cv.view.zoom < z
    for _ in range(2):  # a double right-click
        c.event_generate("<ButtonPress-3>", x=300, y=300)
        c.event_generate("<ButtonRelease-3>", x=300, y=300)
    fresh = fitted_view(cv.ranges, *cv._canvas_size())
    assert cv.view.azimuth == fresh.azimuth and cv.view.zoom == pytest.approx(fresh.zoom)
    assert cv.view.pan == pytest.approx(fresh.pan)
    cv.draw()
    foot = np.asarray(cv.robots[-1].feet[0])
    x, y = cv.screen_of(foot)
    c.event_generate("<Motion>", x=int(round(x)), y=int(round(y)))
    text = cv.hover_var.get()
    assert "LF foot" in text and f"{foot[0]:.3f}" in text


def test_visibility_toggles(app):
    cv = app.canvas3d
    n_all = len(cv.canvas.find_all())
    app.axes_var.set(False)
    app._visibility_changed()
    cv.draw()
    n_no_axes = len(cv.canvas.find_all())
    assert n_no_axes < n_all
    app.robot_var.set(False)
    app._visibility_changed()
    cv.draw()
    assert len(cv.canvas.find_all()) == 0


# Files ---------------------------------------------------------------------------------

@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_opens_every_example_without_change(app, path):
    assert app.open_path(str(path)), app.errors
    assert app.scenario().to_dict() == load_scenario(path).to_dict()
    assert not app.modified
    assert app.root.title() == f"{path.name} — quadruped-gui"


def test_examples_exist():
    assert len(EXAMPLES) >= 5


def test_open_bad_file_shows_message_and_keeps_scenario(app, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "quadruped-gui/scenario@1", "timing": {"total_time": 2}}))
    before = app.scenario().to_dict()
    assert not app.open_path(str(bad))
    assert app.errors and "timing" in app.errors[-1][1]
    assert app.scenario().to_dict() == before


def test_save_and_reopen_round_trip_and_modified_mark(app, tmp_path):
    app.fields["final.px"].var.set("3.5")
    app.fields["final.px"].commit()
    assert app.modified
    path = tmp_path / "mine.json"
    assert app.save_to(str(path))
    assert not app.modified and app.root.title() == "mine.json — quadruped-gui"
    assert load_scenario(path).final.position[0] == 3.5
    app.ask_save_path = lambda *a, **k: str(tmp_path / "other.json")
    app.root.event_generate("<Control-S>")  # save as
    assert (tmp_path / "other.json").exists()


def test_solver_settings_are_opened_and_saved_with_the_scenario(app, tmp_path):
    d = json.loads(Path(EXAMPLES[0]).read_text())
    d["solver"] = {"hessian": "limited-memory", "max_iter": 80}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    assert app.open_path(str(p))
    assert app.hessian_var.get() == "limited-memory" and app.max_iter.committed == "80"
    assert not app.modified
    app.hessian_var.set("exact")
    pump(app.root)
    assert app.modified and app.root.title().startswith("s.json *")
    assert app.save()
    assert json.loads(p.read_text())["solver"] == {"hessian": "exact", "max_iter": 80}


def test_quit_with_unsaved_changes_asks(app):
    app.fields["mass"].var.set("20")
    app.fields["mass"].commit()
    asked = []
    app.ask_yes_no_cancel = lambda title, text: asked.append(text) or None  # Cancel
    app.quit()
    assert asked and not app._closing and app.root.winfo_exists()
    app.ask_yes_no_cancel = lambda title, text: False  # don't save
    app.quit()
    assert app._closing


# Replay (synthetic trajectory, no solve) -----------------------------------------------

def synthetic_trajectory(duration=1.0, n=21) -> Trajectory:
    model = Model()
    t = np.linspace(0.0, duration, n)
    x = np.zeros((n, 25))
    x[:, 0] = 1.0 + t
    x[:, 1] = 1.0
    x[:, 2] = 0.42
    x[:, 6] = 1.0
    feet = model.stance((1.0, 1.0, 0.42), (1.0, 0.0, 0.0, 0.0))
    x[:, 13:] = feet.ravel()
    contact = np.ones((n, 4), bool)
    return Trajectory(t, x, contact, {"name": "synthetic", "status": "optimal", "t": t.tolist(),
                                      "x": x.tolist(), "contact": contact.tolist()})


def test_preview_drops_the_old_path_once_the_poses_change(app):
    app.set_trajectory(synthetic_trajectory(1.0))  # from (1, 1, 0.42) to (2, 1, 0.42)
    app.stop_replay(to_preview=True)
    assert app.canvas3d.path is not None  # start and goal are those of the solved motion
    f = app.fields["final.px"]
    f.var.set("3")
    press_return(f)
    pump(app.root)
    assert app.canvas3d.path is None
    assert app.trajectory is not None and enabled(app.show_button)  # still replayable


def test_replay_runs_in_real_time_and_slider_scrubs(app):
    app.set_trajectory(synthetic_trajectory(1.0))
    assert enabled(app.show_button)
    app.speed_var.set("fast")
    app._speed_changed()
    app.show()
    t0 = time.perf_counter()
    assert pump(app.root, until=lambda: app.replay.finished and not app.replay.playing, timeout=5)
    wall = time.perf_counter() - t0
    assert app.replay.speed == 2.0
    # 1 s at 2× cannot end before 0.5 s of wall time; how close it comes to 0.5 s is
    # measured by benchmarks/bench_gui.py (here only: it is not stalled).
    assert 0.45 < wall < 3.0
    assert app.replay_stats["frames"] >= 10
    assert "1.00 / 1.00" in app.time_label_var.get()
    app._slider_moved("0.5")
    assert app.canvas3d.robots[0].position[0] == pytest.approx(1.5)
    assert "0.50" in app.time_label_var.get()
    app.toggle_pause()  # resume from 0.5
    assert app.replay.playing
    app.toggle_pause()
    assert not app.replay.playing


def test_failed_solve_keeps_previous_trajectory(app):
    traj = synthetic_trajectory()
    app.session.result = traj.result
    app.set_trajectory(traj)
    app.session.start()
    app.worker.poll = lambda: [("iter", 3, 1e-2, 1e-1),
                               ("done", {"status": "infeasible", "iterations": 7, "message": "",
                                         "violations": {"dynamics": 0.3, "no_slip": 0.01}})]
    app._poll()
    assert app.state is AppState.DONE
    assert app.trajectory is traj
    assert "No feasible motion" in app.outcome_var.get() and "dynamics" in app.outcome_var.get()
    assert "previous trajectory is kept" in app.outcome_var.get()
    assert enabled(app.start_button) and not enabled(app.cancel_button)


# Solving (the real solver) -------------------------------------------------------------

@pytest.mark.slow
def test_start_small_solve_then_replay(process_app, tmp_path):
    app = process_app
    assert app.open_path(str(Path(EXAMPLES[0]).parent / "jump.json"))
    assert app.start_solve()
    assert app.state is AppState.SOLVING
    assert not enabled(app.start_button) and enabled(app.cancel_button)
    # The window stays usable meanwhile: edit a field and rotate the view.
    app.fields["final.px"].var.set("3.1")
    app.fields["final.px"].commit()
    app.canvas3d.set_view(app.canvas3d.view.rotated(30, 0))
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=90)
    assert app.trajectory is not None, app.outcome_var.get()
    assert app.outcome_var.get().startswith("Converged"), app.outcome_var.get()
    assert app.session.history and app.session.history[-1][0] >= 1
    assert app.trajectory.result["scenario"]["final"]["position"][0] == 3.0  # as solved
    # Save the result and open it again for replay.
    out = tmp_path / "jump.result.json"
    assert app.save_result(str(out))
    saved = json.loads(out.read_text())
    assert saved["format"] == "quadruped-gui/result@1" and saved["status"] == "optimal"
    first = app.trajectory
    assert app.open_result(str(out)), app.errors
    assert app.trajectory is not first and np.allclose(app.trajectory.x, first.x)
    app.speed_var.set("very fast")
    app._speed_changed()
    app.show()
    assert pump(app.root, until=lambda: app.replay.finished and not app.replay.playing, timeout=10)
    assert app.replay_stats["frames"] > 5
    contacts = [r.contact for r in app.canvas3d.robots]
    assert contacts[0] is not None and all(contacts[0])  # jump ends on all four feet


@pytest.mark.slow
def test_cancel_long_solve_and_close_during_solve(process_app):
    app = process_app
    timing = Timing(10.0, 1.0, 0.5, 0.01)
    grid = GaitGrid.from_presets(timing, ["trot"] * 10)
    app.load(Scenario("long trot", Model(), timing, Pose((1, 1, 0.42)), Pose((3, 1, 0.42)), grid), None)
    assert app.start_solve()
    assert pump(app.root, until=lambda: app.session.iteration >= 1, timeout=90)
    t0 = time.perf_counter()
    app.cancel_button.invoke()
    assert app.state is AppState.CANCELLING and not enabled(app.cancel_button)
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=10)
    # Far sooner than the solve would end; the 1 s target is measured by bench_gui.py.
    assert time.perf_counter() - t0 < 3.0
    assert app.outcome_var.get().startswith("Cancelled")
    assert app.trajectory is None  # nothing replaced
    # Start again and close the window mid-solve: the child ends.
    assert app.start_solve()
    pump(app.root, 0.5)
    proc = app.worker._proc
    assert proc is not None and proc.is_alive()
    app.close()
    assert not proc.is_alive()


def test_show_model_lists_the_model(app):
    app.show_model()
    pump(app.root)
    text = app.model_window.winfo_children()[0].get("1.0", "end")
    assert "mass 30.4214 kg" in text and "LF" in text and "box x" in text
    app.model_window.destroy()


def test_open_result_rejects_a_bad_file(app, tmp_path):
    bad = tmp_path / "bad.result.json"
    bad.write_text("{\"format\": \"quadruped-gui/result@1\"}")
    assert not app.open_result(str(bad))
    assert app.errors and app.trajectory is None


def test_canvas_stacks_items_far_to_near(app):
    cv = app.canvas3d
    for dx, dy in ((123, 17), (-300, -40), (40, 90)):
        cv.set_view(cv.view.rotated(dx, dy))
        cv.draw()
        drawn = set(cv._order)
        stack = [i for i in cv.canvas.find_all() if i in drawn]
        assert stack == cv._order
