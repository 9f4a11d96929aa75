"""A scenario with terrain says so under the 3D view, which does not draw terrain yet:
the plan's feet stand on ground the view leaves out."""

from __future__ import annotations

from pathlib import Path

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from test_window import pump, running_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_the_hint_line_says_when_the_view_leaves_out_the_scenario_terrain():
    path = ROOT / "examples" / "kerb.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        pump(app.root, 0.2)
        hint = app.view.canvas3d.hover_var.get()
        assert "terrain (1 feature)" in hint and "does not draw it" in hint
        app.doc.load(load_scenario(ROOT / "examples" / "walk.json"))
        pump(app.root, 0.2)
        assert "terrain" not in app.view.canvas3d.hover_var.get()
