"""A camera that helps: "fit" frames the start, the goal, the whole path and the feet;
a new plan is framed unless the user moved the camera; the first view frames the robot
and its goal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.scene.scene3d import RobotPose  # noqa: E402
from test_window import BUTTON1_MASK, matching_plan, pump, running_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def framed_points(app) -> np.ndarray:
    doc = app.doc
    pts = []
    for pose in (doc.initial, doc.final):
        r = RobotPose.standing(doc.model, pose.position, pose.quat)
        pts += [np.reshape(r.position, (1, 3)), np.reshape(r.feet, (-1, 3))]
    tr = doc.plan.trajectory
    s = tr.samples(np.linspace(0.0, tr.duration, 200))
    pts += [tr.com_path(), s.feet.reshape(-1, 3)]
    return np.vstack(pts)


def assert_inside_with_margin(app, pts, margin=0.03) -> None:
    cv = app.view.canvas3d
    w, h = cv._canvas_size()
    xy = np.array([cv.screen_of(p) for p in pts])
    assert xy[:, 0].min() >= margin * w and xy[:, 0].max() <= (1 - margin) * w, (xy[:, 0].min(), xy[:, 0].max(), w)
    assert xy[:, 1].min() >= margin * h and xy[:, 1].max() <= (1 - margin) * h, (xy[:, 1].min(), xy[:, 1].max(), h)


@pytest.mark.parametrize("example", ["walk", "run"])
def test_fit_frames_start_goal_path_and_feet_mid_replay(example):
    path = ROOT / "examples" / f"{example}.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        pump(app.root, 0.3)
        d = app.doc.timing.total_time
        matching_plan(app, d, int(round(d / 0.05)) + 1)
        pump(app.root, 0.1)
        app.replay_bar.seek(0.5 * d)  # one robot drawn, mid-way: fit still frames all
        app.view.fit()
        app.view.canvas3d.draw()
        assert_inside_with_margin(app, framed_points(app))
        for preset in ("top", "side"):
            app.view.canvas3d.fit(preset)
            assert_inside_with_margin(app, framed_points(app))


def test_a_new_plan_is_framed_unless_the_user_moved_the_camera():
    path = ROOT / "examples" / "walk.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        pump(app.root, 0.3)
        cv = app.view.canvas3d
        start = [app.doc.initial.position, app.doc.final.position]
        w, h = cv._canvas_size()
        for p in start:  # the first view frames the robot and its goal
            x, y = cv.screen_of(p)
            assert 0 < x < w and 0 < y < h
        d = app.doc.timing.total_time
        matching_plan(app, d, int(round(d / 0.05)) + 1)
        pump(app.root, 0.1)
        assert_inside_with_margin(app, framed_points(app))  # a new plan: framed without asking
        c = cv.canvas
        c.event_generate("<ButtonPress-1>", x=300, y=200)
        c.event_generate("<Motion>", x=360, y=220, state=BUTTON1_MASK)
        moved = cv.view
        matching_plan(app, d, int(round(d / 0.05)) + 1)  # another plan: the user's camera stays
        pump(app.root, 0.1)
        assert cv.view == moved
        app.view.fit()  # until the next fit
        assert cv.view != moved and not cv.user_moved


def test_a_fitted_view_is_fitted_again_when_the_canvas_changes_size_until_the_user_moves_it():
    """The first view is fitted before the panes take their sizes; at 1024 × 640 the
    body's top was cut once the 3D view got its final size."""
    path = ROOT / "examples" / "walk.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        pump(app.root, 0.3)
        cv = app.view.canvas3d
        app.view.fit()
        cv.draw()
        pts = cv.content_points()
        size = cv._canvas_size()
        app.root.geometry("1004x550")
        pump(app.root, 0.5)
        cv.draw()
        assert cv._canvas_size() != size
        assert_inside_with_margin(app, pts, margin=0.0)
        c = cv.canvas  # once the user moves the camera, a resize keeps the user's view
        c.event_generate("<ButtonPress-1>", x=200, y=100)
        c.event_generate("<Motion>", x=240, y=120, state=BUTTON1_MASK)
        moved = cv.view
        app.root.geometry("1346x678")
        pump(app.root, 0.5)
        cv.draw()
        assert cv.view == moved
