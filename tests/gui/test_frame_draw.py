"""A replay frame touches only what moved: the 3D canvas keeps its items (coords updates),
restacks only the items whose depth order changed, and an unchanged frame makes no Tk
call that repaints; the stacking stays far to near with every overlay on."""

from __future__ import annotations

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from test_plan_panels import app, open_plan  # noqa: E402,F401
from quadruped_gui.gui.goal_marker import TAG  # noqa: E402
from quadruped_gui.scene.scene3d import OVERLAYS  # noqa: E402


def all_overlays(app):
    for name in OVERLAYS:
        app.view.overlay_vars[name].set(True)
    app.view.overlays_changed()


def test_frames_keep_items_and_the_stacking(app):
    open_plan(app)
    all_overlays(app)
    cv = app.view.canvas3d
    duration = app.doc.plan.trajectory.duration
    app.replay_bar.seek(0.0)
    app.root.update_idletasks()
    items = dict(cv._items)
    for t in np.linspace(0.0, duration, 25):
        app.replay_bar.seek(float(t))
        app.root.update_idletasks()
        drawn = set(cv._order)
        assert [i for i in cv.canvas.find_all() if i in drawn] == cv._order  # far to near
        changed = [k for k, v in items.items() if k in cv._items and cv._items[k] != v]
        assert not changed, changed  # kept, not recreated
    # The same frame again: nothing moves, nothing is restacked, the legend stays on top.
    raises = cv.raises
    calls = []
    c = cv.canvas
    cmd = c.register(lambda command, op: calls.append(command.split()[1]))
    c.tk.call("trace", "add", "execution", c._w, "enter", cmd)  # every Tcl call on the canvas
    try:
        cv.draw()
    finally:
        c.tk.call("trace", "remove", "execution", c._w, "enter", cmd)
    assert cv.raises == raises and not cv.restacked
    assert not [c for c in calls if c in ("coords", "raise", "lower", "itemconfigure")], calls
    stack = list(cv.canvas.find_all())
    assert cv._legend_item is not None and stack.index(cv._legend_item) > max(stack.index(i) for i in cv._order)
    assert all(TAG in cv.canvas.gettags(i) for i in stack[stack.index(cv._legend_item) + 1:])  # the goal marker
