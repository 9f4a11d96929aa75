"""The window's reach checks, failure mark on the grid, swing arcs in replay and the
gait suggestions (driven on an X display, with a worker that sends nothing)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from test_window import SilentWorker, matching_plan, pump, running_app, type_in  # noqa: E402

from quadruped_gui.gui.logic import AppState  # noqa: E402
from quadruped_gui.schedule.gait import GaitGrid, Timing  # noqa: E402
from quadruped_gui.studies.gait_search import Ranked  # noqa: E402
from quadruped_gui.gui.failure_mark import FailureMark  # noqa: E402
from quadruped_gui.gait_grid import CELL_HEIGHT, RULER_HEIGHT  # noqa: E402
from quadruped_gui.gui.suggest_gaits import apply_gait, gait_words  # noqa: E402
from quadruped_gui.files.scenario import Scenario  # noqa: E402
from quadruped_gui.files.solver_settings import SOLVER_SETTINGS  # noqa: E402
from quadruped_gui.srbd import FEET  # noqa: E402
from quadruped_gui.schedule.swing import swing_arc  # noqa: E402


@pytest.fixture
def app():
    with running_app("thread") as a:
        a.solve_panel.worker = SilentWorker()
        yield a


def test_an_unreachable_start_height_is_shown_at_its_field_and_blocks_start(app):
    rm, mf = app.reach_marks, app.motion_form
    assert rm.current == [] and not rm.marked("initial.pz")
    type_in(mf.fields["initial.pz"], "1.5")
    pump(app.root, until=lambda: rm.current, timeout=10)
    assert app.doc.initial.position[2] == 1.5  # a height above the ground is a valid value
    msg = rm.message_for("initial.position")
    assert "CoM height 1.5 m is out of the legs' reach" in msg and msg in rm.messages.get()
    assert rm.marked("initial.pz") and not rm.marked("final.pz")
    worker = app.solve_panel.worker
    assert not app.start_solve()
    assert not hasattr(worker, "job")  # nothing was sent
    assert "initial.position: CoM height 1.5 m" in app.outcome
    type_in(mf.fields["initial.pz"], "0.42")
    pump(app.root, until=lambda: not rm.current, timeout=10)
    assert rm.messages.get() == "" and not rm.marked("initial.pz")
    assert app.start_solve() and hasattr(worker, "job")


def test_the_reach_message_follows_typing_before_the_value_is_committed(app):
    rm, f = app.reach_marks, app.motion_form.fields["final.pz"]
    f.var.set("0.9")  # typed, not committed
    pump(app.root)
    assert rm.message_for("final.position").startswith("final.position: CoM height 0.9 m")
    assert rm.marked("final.pz") and app.doc.final.position[2] == 0.42
    f.var.set("0.4")
    pump(app.root)
    assert rm.current == [] and not rm.marked("final.pz")
    f.var.set("-1")  # not a pose: the committed one is checked
    pump(app.root)
    assert rm.current == []
    f.var.set("3")
    pump(app.root)
    type_in(f, "3")
    pump(app.root, until=lambda: rm.current, timeout=10)
    assert rm.marked("final.pz") and app.doc.final.position[2] == 3.0


def test_a_tilted_goal_out_of_reach_is_shown_at_the_goal_height_and_undo_clears_it(app):
    rm, mf = app.reach_marks, app.motion_form
    type_in(mf.fields["final.ex"], "30")
    pump(app.root, until=lambda: rm.current, timeout=10)
    assert [k for k, _ in rm.current] == ["final.position"]
    assert "at a tilt of 0° about y and 30° about x" in rm.message_for("final.position")
    assert rm.marked("final.pz") and not rm.marked("initial.pz")
    app.undo()
    pump(app.root, until=lambda: not rm.current, timeout=10)
    assert not rm.marked("final.pz") and rm.messages.get() == ""


def test_a_tilt_problem_marks_both_tilt_fields(app, monkeypatch):
    rm = app.reach_marks
    monkeypatch.setattr(rm, "problems", lambda: [("final.euler_zyx_deg", "final.euler_zyx_deg: out of reach")])
    rm.refresh()
    assert rm.marked("final.ey") and rm.marked("final.ex") and not rm.marked("final.ez")
    assert rm.messages.get() == "final.euler_zyx_deg: out of reach"
    monkeypatch.setattr(rm, "problems", lambda: [])
    rm.refresh()
    assert not rm.marked("final.ey") and not rm.marked("final.ex")


def test_a_leg_too_short_for_the_height_shows_when_the_model_changes(app):
    rm = app.reach_marks
    type_in(app.model_form.fields["leg_height"], "0.05")
    pump(app.root, until=lambda: rm.current, timeout=10)
    keys = {k for k, _ in rm.current}
    assert keys == {"initial.position", "final.position"}
    assert rm.marked("initial.pz") and rm.marked("final.pz")


def failed_result(app, leg="LF", t=1.2):
    sent = app.doc.to_dict()
    return {"format": "quadruped-gui/result@1", "status": "max_iter", "iterations": 500, "message": "",
            "violations": {"dynamics": 0.28}, "scenario": sent,
            "failure": {"group": "dynamics" if leg is None else "kinematics", "t": t, "knot": int(t / 0.05),
                        "leg": leg, "value": 0.28, "unit": "m", "hint": None}}


@pytest.mark.parametrize("leg, rows", [("RF", (2, 2)), (None, (0, 3))])
def test_a_failed_solve_marks_its_time_on_the_grid(app, leg, rows):
    sp, gp, fm = app.solve_panel, app.grid_panel, app.failure_mark
    assert fm.line_coords() is None
    assert app.start_solve()
    sp.handle(("done", failed_result(app, leg)))
    where = "leg RF, at t = 1.20 s" if leg else "dynamics, at t = 1.20 s"
    assert where in app.outcome
    x0, y0, x1, y1 = fm.line_coords()
    assert x0 == x1 == pytest.approx(gp.x_of_time(1.2))
    assert (y0, y1) == (RULER_HEIGHT + rows[0] * CELL_HEIGHT, RULER_HEIGHT + (rows[1] + 1) * CELL_HEIGHT)
    gp.set_zoom(2.0)  # a rebuilt grid keeps the mark, at the new scale
    assert fm.line_coords()[0] == pytest.approx(gp.x_of_time(1.2))
    # A solve that converges takes the mark away.
    assert app.start_solve()
    ok = dict(matching_plan(app).result)
    app.doc.clear_plan()
    sp.handle(("done", ok))
    assert fm.line_coords() is None


def test_the_failure_mark_goes_when_another_scenario_is_opened(app):
    assert app.start_solve()
    app.solve_panel.handle(("done", failed_result(app)))
    assert app.failure_mark.line_coords() is not None
    app.new_scenario()
    assert app.failure_mark.line_coords() is None


def test_failure_mark_ignores_a_failure_without_a_time(app):
    fm = FailureMark(app.doc, app.grid_panel)
    fm.on_result({"status": "max_iter", "failure": {"group": None}})
    assert fm.failure is None and fm.line_coords() is None


def swing_plan(app, swing_height):
    """A plan whose LF foot swings over knots 8–12 (peak at 10); model swing height set."""
    plan = matching_plan(app, duration=1.0, n=21)
    result = dict(plan.result)
    x = np.array(result["x"])
    contact = np.ones((21, 4), bool)
    contact[8:13, 0] = False
    x[8:13, FEET.start + 2] = [0.04, 0.07, 0.08, 0.07, 0.04]
    sent = dict(result["scenario"])
    sent["model"] = dict(sent["model"], swing_height=swing_height)
    result.update(x=x.tolist(), contact=contact.tolist(), scenario=sent)
    return app.doc.set_plan(result, sent), x


@pytest.mark.parametrize("height", [0.05, 0.0])
def test_replay_draws_a_swing_foot_on_an_arc_when_the_model_has_a_swing_height(app, height):
    plan, x = swing_plan(app, height)
    t = plan.trajectory.t
    tm = 0.5 * (t[8] + t[9])  # between the first two free knots of the swing
    app.view.show_frame(tm)
    z = app.view.canvas3d.robots[0].feet[0][2]
    straight = 0.5 * (x[8, FEET.start + 2] + x[9, FEET.start + 2])
    if height > 0:
        assert z == pytest.approx(swing_arc(plan.trajectory, tm)[0, 2])
        assert z > straight + 1e-4
        assert app.view.canvas3d.robots[0].feet[1] == pytest.approx(tuple(x[8, FEET][3:6]))  # planted
    else:
        assert z == pytest.approx(straight)


def test_solver_settings_and_swing_height_have_their_widgets(app):
    sp = app.solve_panel
    for s in SOLVER_SETTINGS:
        assert s.key in sp.setting_vars or s.key in sp.setting_fields or s.key in sp.setting_switches
    for key, choice in (("transcription", "accurate"), ("linear_solver", "mumps")):
        sp.setting_vars[key].set(choice)
        sp._choice(key)
        assert app.doc.settings[key] == choice
    assert app.start_solve()
    scenario_dict, settings = sp.worker.job
    assert scenario_dict["solver"]["transcription"] == "accurate" and settings["transcription"] == "accurate"
    assert settings["joint_limits"] is False
    sp.setting_checks["joint_limits"].invoke()  # the check box: on, and undoable
    assert app.doc.settings["joint_limits"] is True
    app.doc.undo()
    assert app.doc.settings["joint_limits"] is False and not sp.setting_switches["joint_limits"].get()
    assert "swing_height" in app.model_form.fields
    type_in(app.model_form.fields["swing_height"], "0.06")
    assert app.doc.model.swing_height == 0.06


def test_every_solver_setting_shows_inside_the_side_panel_at_1366x768():
    with running_app("thread", geometry="1366x768+0+0") as a:
        a.side.select(a.side_tabs["Solver"])
        pump(a.root, 0.3)
        side = a.side
        right = side.winfo_rootx() + side.winfo_width() + 1
        bottom = a.root.winfo_rooty() + a.root.winfo_height() + 1
        sp = a.solve_panel
        widgets = [sp.setting_fields[k].entry for k in sp.setting_fields]
        widgets += list(sp.setting_boxes.values()) + list(sp.setting_checks.values())
        assert len(widgets) == len(SOLVER_SETTINGS)
        for w in widgets:
            assert w.winfo_ismapped() and w.winfo_width() > 20, w
            assert w.winfo_rootx() + w.winfo_width() <= right, w
            assert w.winfo_rooty() + w.winfo_height() <= bottom, w


def ranked(presets, period, score, base):
    t = base.timing
    timing = Timing(t.total_time, t.cycle_period, period, t.dt)
    grid = GaitGrid(timing)
    for c, p in enumerate(presets):
        grid.apply_preset(p, c)
    s = Scenario(base.name, base.model, timing, base.initial, base.final, grid, dict(base.extra))
    return Ranked(s, tuple(presets), period, score, {"status": "optimal", "iterations": 30})


class FakeSearch:
    """A search that reports progress, then waits for the test (or a stop)."""

    def __init__(self, results):
        self.results = results
        self.release = threading.Event()
        self.calls = []

    def __call__(self, scenario, n, budget, progress, should_stop):
        self.calls.append((scenario, n, budget))
        for i in range(1, 3):
            progress(i, budget, None if i == 1 else self.results[0])
        while not self.release.wait(0.02):
            if should_stop():
                return self.results[-1:]
        return self.results


def test_suggest_gaits_runs_in_the_background_and_applies_one_undoable_edit(app):
    doc = app.doc
    base = doc.scenario()
    cycles = base.timing.n_cycles
    fake = FakeSearch([ranked(["walk"] * cycles, 0.25, 1.5, base),
                       ranked(["pace"] * (cycles - 1) + ["trot"], 0.5, 2.0, base)])
    app.suggest_search = fake
    d = app.suggest_gaits()
    d.budget_var.set("6")
    before_cells, before_timing = doc.cells.copy(), doc.timing
    assert d.start()
    pump(app.root, until=lambda: "2 of 6" in d.status_var.get(), timeout=20)
    assert d.running and "best objective so far 1.5" in d.status_var.get()
    assert d.progress["value"] == 2 and not d.apply_button.instate(["!disabled"])
    type_in(app.motion_form.fields["final.px"], "2.5")  # the window answers meanwhile
    fake.release.set()
    pump(app.root, until=lambda: not d.running, timeout=20)
    assert fake.calls[0][2] == 6 and fake.calls[0][0].final.position[0] == 2.0
    rows = [d.table.item(i)["values"] for i in d.table.get_children()]
    assert [r[0] for r in rows] == [1, 2] and str(rows[1][2]) == "0.5"
    assert gait_words(fake.results[1]) == f"pace ×{cycles - 1}, trot"
    d.table.selection_set("1")
    pump(app.root)
    assert d.apply_selected()
    assert doc.timing.gait_period == 0.5 and np.array_equal(doc.cells, fake.results[1].scenario.grid.cells)
    assert doc.final.position[0] == 2.5  # only the gait changed
    assert doc.undo_label == "suggested gait"
    app.undo()
    assert doc.timing == before_timing and np.array_equal(doc.cells, before_cells)
    assert doc.final.position[0] == 2.5
    d.close()


def test_suggest_gaits_cancel_offers_what_was_solved(app):
    base = app.doc.scenario()
    fake = FakeSearch([ranked(["trot"] * base.timing.n_cycles, 0.25, 1.0, base),
                       ranked(["walk"] * base.timing.n_cycles, 0.25, 3.0, base)])
    app.suggest_search = fake
    d = app.suggest_gaits()
    assert d.start()
    pump(app.root, until=lambda: "2 of" in d.status_var.get(), timeout=20)
    d.cancel()
    pump(app.root, until=lambda: not d.running, timeout=20)
    assert d.stopped and "Cancelled" in d.status_var.get() and len(d.suggestions) == 1
    assert d.wait(10)
    assert app.suggest_gaits() is d  # one dialog at a time
    d.close()


def test_suggest_gaits_reports_a_failed_search(app):
    def broken(scenario, **kw):
        raise RuntimeError("no workers")

    app.suggest_search = broken
    d = app.suggest_gaits()
    assert d.start()
    pump(app.root, until=lambda: not d.running, timeout=20)
    assert "no workers" in d.status_var.get() and d.suggestions == []
    d.budget_var.set("0")
    assert not d.start() and "budget" in d.status_var.get()
    d.budget_var.set("4")
    type_in(app.motion_form.fields["final.pz"], "2")
    assert not d.start() and "Cannot search: final.position: CoM height 2 m" in d.status_var.get()
    assert not d.running
    d.close()


def test_apply_gait_is_one_step_even_when_the_timing_changes(app):
    doc = app.doc
    base = doc.scenario()
    r = ranked(["walk"] * base.timing.n_cycles, 0.1, 1.0, base)
    n_undo = len(doc._undo)
    assert apply_gait(doc, r.scenario)
    assert len(doc._undo) == n_undo + 1 and doc.timing.gait_period == 0.1
    assert not apply_gait(doc, r.scenario)  # no change: no step


@pytest.mark.slow
def test_suggest_gaits_with_the_real_search_on_a_small_budget(app):
    from quadruped_gui.files.scenario import load_scenario
    from test_window import ROOT

    app.load(load_scenario(ROOT / "examples" / "walk.json"), None)
    d = app.suggest_gaits()
    d.budget_var.set("3")
    assert d.start()
    assert pump(app.root, until=lambda: not d.running, timeout=300)
    assert d.suggestions, d.status_var.get()
    assert all(s.score is not None for s in d.suggestions)
    assert d.apply_selected() and app.doc.undo_label == "suggested gait"
    d.close()


@pytest.mark.slow
def test_a_real_solve_stopped_by_the_iteration_limit_marks_its_failure_on_the_grid():
    with running_app("thread") as a:
        type_in(a.solve_panel.setting_fields["max_iter"], "3")
        assert a.start_solve()
        assert pump(a.root, until=lambda: a.state not in (AppState.SOLVING, AppState.CANCELLING), timeout=300)
        assert "Not converged after 3 iterations" in a.outcome and "at t = " in a.outcome
        f = a.failure_mark.failure
        assert f is not None and f"at t = {f['t']:.2f} s" in a.outcome
        x0, _, x1, _ = a.failure_mark.line_coords()
        assert x0 == x1 == pytest.approx(a.grid_panel.x_of_time(f["t"]))
