"""Warm re-solves, live mode and the goal marker, in the real window."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App  # noqa: E402
from quadruped_gui.gui.logic import AppState  # noqa: E402
from quadruped_gui.srbd import Model  # noqa: E402
from quadruped_gui.gui.worker import ThreadSolver  # noqa: E402
from test_window import pump, running_app, type_in  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


class FakeSolver:
    """A solve function for a ``ThreadSolver``: ``steps`` iterations of ``pause`` s each
    (stopping when asked), then a straight-line plan of the scenario it was given.
    ``calls`` records (final x, warm start given, cancelled) per solve."""

    def __init__(self, steps=8, pause=0.05):
        self.steps, self.pause = steps, pause
        self.calls: list[list] = []
        self.lock = threading.Lock()

    def __call__(self, scenario, options=None, progress=None, should_stop=None, warm_start=None):
        call = [scenario.final.position[0], warm_start is not None, False]
        with self.lock:
            self.calls.append(call)
        for k in range(self.steps):
            if should_stop is not None and should_stop():
                call[2] = True
                return {"status": "cancelled", "iterations": k, "message": f"Cancelled after {k} iterations."}
            time.sleep(self.pause)
            if progress is not None:
                progress(k, 10.0 ** -k, 1e-3)
        t = scenario.timing.times
        n = len(t)
        x = np.zeros((n, 25))
        s = t / t[-1]
        a, b = np.array(scenario.initial.position), np.array(scenario.final.position)
        x[:, :3] = a + s[:, None] * (b - a)
        x[:, 6] = 1.0
        x[:, 13:] = Model().stance(tuple(a), (1.0, 0.0, 0.0, 0.0)).ravel()
        return {"format": "quadruped-gui/result@1", "name": scenario.name, "status": "optimal",
                "message": f"Converged in {self.steps} iterations.", "iterations": self.steps,
                "t": t.tolist(), "x": x.tolist(), "u": np.zeros((n - 1, 12)).tolist(),
                "contact": np.ones((n, 4), bool).tolist(), "scenario": scenario.to_dict()}


@pytest.fixture
def fake_app():
    solver = FakeSolver()
    root = tk.Tk()
    root.geometry("1500x950+0+0")
    a = App(root, worker=ThreadSolver(solver))
    a.ask_yes_no_cancel = lambda title, text: False
    a.fake = solver
    try:
        pump(root, 0.1)
        yield a
    finally:
        if not a._closing:
            root.update_idletasks()
            a.close()


def idle(app) -> bool:
    return app.state is AppState.DONE and not app.solve_panel.live.pending


# Warm start -------------------------------------------------------------------------------

def test_start_solves_warm_from_the_plan_unless_cold_is_ticked(fake_app):
    app, sp = fake_app, fake_app.solve_panel
    assert sp.warm_start_source() is None  # no plan yet
    assert app.start_solve()
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=30)
    assert app.doc.plan_current and app.fake.calls[-1][1] is False
    assert "warm" not in app.outcome.lower()
    type_in(app.motion_form.fields["final.px"], "2.1")
    assert not app.doc.plan_current
    assert sp.warm_start_source() is app.doc.plan.result
    assert app.start_solve()
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=30)
    assert app.fake.calls[-1][:2] == [2.1, True]
    assert app.doc.plan_current and app.doc.plan.result["warm_start"] is True
    assert "Warm start from the previous plan" in app.outcome
    sp.cold_var.set(True)
    type_in(app.motion_form.fields["final.px"], "2.2")
    assert sp.warm_start_source() is None
    assert app.start_solve()
    assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=30)
    assert app.fake.calls[-1][:2] == [2.2, False] and app.doc.plan.result["warm_start"] is False


def test_a_warm_start_that_cannot_be_mapped_falls_back_to_cold():
    from quadruped_gui.gui.worker import run_job
    from quadruped_gui.gui.document import default_scenario

    seen = []

    def solve(scenario, options=None, progress=None, should_stop=None, warm_start=None):
        seen.append(warm_start is not None)
        if warm_start is not None:
            raise ValueError("warm start: expected a plan")
        return {"status": "optimal", "iterations": 3}

    msgs = []
    run_job(default_scenario().to_dict(), None, msgs.append, lambda: False, solve, warm_start={"t": []})
    assert seen == [True, False]
    assert msgs[-1][0] == "done" and msgs[-1][1]["warm_start"] is False


@pytest.mark.slow
def test_a_small_goal_edit_re_solves_warm_in_fewer_iterations_through_the_process_worker():
    with running_app("process") as app:
        assert app.open_path(str(ROOT / "examples" / "jump.json"))
        x0 = app.doc.final.position[0]
        assert app.start_solve()
        assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=120)
        cold = app.doc.plan.result
        assert cold["status"] == "optimal" and cold["warm_start"] is False, app.outcome
        type_in(app.motion_form.fields["final.px"], f"{x0 + 0.1:g}")
        assert app.start_solve()
        assert pump(app.root, until=lambda: app.state is AppState.DONE, timeout=120)
        warm = app.doc.plan.result
        assert warm["warm_start"] is True and warm["status"] in ("optimal", "acceptable"), app.outcome
        assert app.doc.plan_current
        assert warm["iterations"] < cold["iterations"]
        assert "Warm start" in app.outcome


# Live mode --------------------------------------------------------------------------------

def test_live_mode_two_quick_edits_make_one_current_plan_for_the_last(fake_app):
    app, live = fake_app, fake_app.solve_panel.live
    live.button.invoke()
    assert live.on
    type_in(app.motion_form.fields["final.px"], "2.3")
    type_in(app.motion_form.fields["final.px"], "2.6")
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    calls = app.fake.calls
    assert calls[-1][0] == 2.6 and not calls[-1][2]
    # Normally one solve; on a stalled machine the first may have started, then it was cancelled.
    assert all(c[2] for c in calls[:-1]), calls
    assert app.doc.plan.result["scenario"]["final"]["position"][0] == 2.6
    assert app.replay_bar.can_play and app.replay_bar.active  # the replay shows the new plan
    # The next edit re-solves warm from that plan; the orientation fields count too.
    n = len(calls)
    type_in(app.motion_form.fields["final.ez"], "10")
    assert pump(app.root, until=lambda: len(calls) > n and idle(app) and app.doc.plan_current, timeout=30)
    assert calls[-1][1] is True and app.doc.plan.result["warm_start"] is True


def test_live_mode_cancels_a_stale_solve_and_keeps_only_the_current_plan(fake_app):
    app, live = fake_app, fake_app.solve_panel.live
    app.fake.steps, app.fake.pause = 400, 0.05  # 20 s unless cancelled
    live.set(True)
    type_in(app.motion_form.fields["final.px"], "2.3")
    assert pump(app.root, until=lambda: app.state is AppState.SOLVING, timeout=30)
    app.fake.steps = 4
    type_in(app.motion_form.fields["final.px"], "2.7")
    assert app.state is AppState.CANCELLING  # cancelled at once, not at the end of the quiet time
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    assert [c[0] for c in app.fake.calls] == [2.3, 2.7]
    assert app.fake.calls[0][2] is True and app.fake.calls[1][2] is False
    assert live.starts == 2


def test_a_playing_replay_plays_on_with_the_new_plan_of_a_live_edit(fake_app):
    app, rb = fake_app, fake_app.replay_bar
    assert app.start_solve()
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    rb.loop_var.set(True)
    rb.set_speed("slow")
    rb.play(from_start=True)
    pump(app.root, 0.6)
    assert rb.playing
    app.solve_panel.live.set(True)
    type_in(app.motion_form.fields["final.px"], "2.4")
    # The previous plan plays on, greyed, until the new one arrives.
    assert not app.doc.plan_current
    pump(app.root, 0.05)
    assert rb.playing and rb.can_play
    assert all(r.ghost for r in app.view.canvas3d.robots)
    was = rb.clock.time()
    assert was > 0.0
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    assert app.doc.plan.result["scenario"]["final"]["position"][0] == 2.4
    assert rb.playing and rb.active  # on with the new plan, from about where it was
    assert rb.clock.time() >= min(was, rb.duration) - 1e-9
    pump(app.root, 0.05)
    assert not any(r.ghost for r in app.view.canvas3d.robots)  # the new plan: not greyed
    # A paused replay stays paused when the next plan comes.
    rb.pause()
    type_in(app.motion_form.fields["final.px"], "2.5")
    assert rb._resume_at is None  # it was paused
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    assert not rb.playing


def _click_cell(app):
    gp = app.grid_panel
    x, y = gp.cell_centre(0, 1)
    gp.canvas.event_generate("<ButtonPress-1>", x=int(x), y=int(y))
    gp.canvas.event_generate("<ButtonRelease-1>", x=int(x), y=int(y))


def _finer(app):
    from quadruped_gui.schedule.gait import Timing
    t = app.doc.timing
    app.doc.set_timing(Timing(t.total_time, t.cycle_period, t.gait_period, t.dt / 2))


LIVE_EDITS = {
    "grid cell": _click_cell,
    "timing": _finer,
    "model field": lambda app: type_in(app.model_form.fields["mass"], "13"),
    "solver setting": lambda app: app.doc.set_setting("max_iter", 333),
    "terrain edit": lambda app: app.terrain_form.add("box"),
}


@pytest.mark.parametrize("edit", list(LIVE_EDITS))
def test_live_mode_re_solves_after_every_edit_that_changes_the_plan(fake_app, edit):
    app = fake_app
    assert app.start_solve()
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    app.solve_panel.live.set(True)
    starts = app.solve_panel.live.starts
    LIVE_EDITS[edit](app)
    assert not app.doc.plan_current
    assert pump(app.root, until=lambda: idle(app) and app.doc.plan_current, timeout=30)
    assert app.solve_panel.live.starts == starts + 1
    assert len(app.fake.calls) == 2


def test_live_mode_off_does_not_solve(fake_app):
    app = fake_app
    type_in(app.motion_form.fields["final.px"], "2.3")
    pump(app.root, 0.8)
    assert app.fake.calls == [] and app.state is not AppState.SOLVING


# Goal marker ------------------------------------------------------------------------------

BUTTON1_MASK, SHIFT_MASK = 0x100, 0x0001


def left_drag(canvas, a, b, shift=False, steps=4):
    extra = SHIFT_MASK if shift else 0
    canvas.event_generate("<ButtonPress-1>", x=int(round(a[0])), y=int(round(a[1])), state=extra)
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        p = (1 - s) * np.asarray(a, float) + s * np.asarray(b, float)
        canvas.event_generate("<Motion>", x=int(round(p[0])), y=int(round(p[1])), state=BUTTON1_MASK | extra)
    canvas.event_generate("<ButtonRelease-1>", x=int(round(b[0])), y=int(round(b[1])), state=BUTTON1_MASK | extra)


def ground_tolerance(cv, at) -> float:
    """Metres per screen pixel near ``at`` on the ground (rounding of event coordinates)."""
    u0 = np.array(cv.screen_of(at))
    du = np.array(cv.screen_of(np.asarray(at) + [0.01, 0.0, 0.0])) - u0
    dv = np.array(cv.screen_of(np.asarray(at) + [0.0, 0.01, 0.0])) - u0
    return 0.01 / min(np.linalg.norm(du), np.linalg.norm(dv)) + 1e-3


def test_dragging_the_goal_marker_moves_the_goal_on_the_ground_as_one_undo_step(fake_app):
    app, doc = fake_app, fake_app.doc
    cv = app.view.canvas3d
    cv.draw()
    before = doc.final
    view_before = cv.view
    x, y, z = before.position
    start = cv.screen_of((x, y, 0.0))
    goal = (x + 0.5, y + 0.3, 0.0)
    end = cv.screen_of(goal)
    left_drag(cv.canvas, start, end)
    pump(app.root)
    tol = 2 * ground_tolerance(cv, goal)  # both ends rounded to whole pixels
    assert abs(doc.final.position[0] - goal[0]) < tol and abs(doc.final.position[1] - goal[1]) < tol
    assert doc.final.position[2] == z and doc.final.euler_zyx_deg == before.euler_zyx_deg
    assert cv.view == view_before  # the drag moved the goal, not the view
    assert app.edit_menu.entrycget(0, "label") == "Undo goal position"
    assert app.motion_form.fields["final.px"].var.get() == f"{doc.final.position[0]:g}"
    # The marker is drawn where the goal now is.
    ring = app.view.goal_marker._ring_uv
    assert np.allclose(ring.mean(axis=0)[:2], cv.screen_of((doc.final.position[0], doc.final.position[1], 0)),
                       atol=8)
    app.undo()  # the whole drag at once
    assert doc.final == before and doc.undo_label is None
    # Shift+drag from anywhere on the ground moves the goal by the pointer's ground motion.
    a, b = (3.0, 2.0, 0.0), (2.8, 2.4, 0.0)
    left_drag(cv.canvas, cv.screen_of(a), cv.screen_of(b), shift=True)
    pump(app.root)
    tol = 2 * ground_tolerance(cv, b)
    assert abs(doc.final.position[0] - (x - 0.2)) < tol and abs(doc.final.position[1] - (y + 0.4)) < tol
    assert app.edit_menu.entrycget(0, "label") == "Undo goal position"
    app.undo()
    assert doc.final == before
    # A plain left drag elsewhere still rotates the view.
    left_drag(cv.canvas, cv.screen_of(a), cv.screen_of(b))
    pump(app.root)
    assert doc.final == before and cv.view != view_before


def test_a_goal_drag_in_live_mode_re_solves_once_for_where_it_ends(fake_app):
    app, doc = fake_app, fake_app.doc
    cv = app.view.canvas3d
    cv.draw()
    app.solve_panel.live.set(True)
    x, y, _ = doc.final.position
    left_drag(cv.canvas, cv.screen_of((x, y, 0.0)), cv.screen_of((x + 0.4, y - 0.2, 0.0)), steps=8)
    assert pump(app.root, until=lambda: idle(app) and doc.plan_current, timeout=30)
    calls = app.fake.calls
    assert abs(calls[-1][0] - doc.final.position[0]) < 1e-12 and not calls[-1][2]
    assert all(c[2] for c in calls[:-1])
    # Both ends of the drag are rounded to whole pixels.
    tol = 2 * ground_tolerance(cv, (x + 0.4, y - 0.2, 0.0))
    assert abs(doc.plan.result["scenario"]["final"]["position"][0] - (x + 0.4)) < tol
