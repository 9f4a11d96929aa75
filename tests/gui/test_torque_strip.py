"""The timeline panel's torque strip for a robot with legs: drawn, read out, and its menu entry
greyed for a plan of the seed robot (on a real X display)."""

from __future__ import annotations

import pytest

tk = pytest.importorskip("tkinter")

from plans import solved_robot_result  # noqa: E402
from quadruped_gui.outputs.timeline import STRIPS  # noqa: E402
from test_plan_panels import app, open_plan  # noqa: E402,F401
from test_window import pump  # noqa: E402


def torque_entry_state(panel):
    return str(panel.strips_menu.entrycget(list(STRIPS).index("torque"), "state"))


def test_the_torque_strip_shows_for_a_robot_with_legs_and_not_for_the_seed(app):  # noqa: F811
    panel = app.timeline_panel
    open_plan(app)  # the seed's stepped trot
    assert torque_entry_state(panel) == "disabled"
    panel.set_strips(["force", "torque"])
    pump(app.root, 0.2)
    assert tuple(panel.timeline.axes) == ("force",)  # no legs: the strip is left out
    open_plan(app, solved_robot_result(), "go2.result.json")
    assert torque_entry_state(panel) == "normal"
    assert tuple(panel.timeline.axes) == ("force", "torque")
    text = panel.readout(0.7)
    assert "τ/limit LF 0." in text and " RH 0." in text  # the legs in stance at 0.7 s
    panel.canvas.draw()
    ax = panel.timeline.axes["torque"]
    assert ax.get_ylabel() == "|τ| / limit"
