"""A scenario with terrain: the 3D view draws its features (it left them out, and its
hint said so) and the hint line says where the terrain is edited; flat ground again
takes the faces and the words away."""

from __future__ import annotations

from pathlib import Path

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from test_window import pump, running_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def feature_items(app) -> list:
    cv = app.view.canvas3d
    return [item for key, item in cv._items.items() if key[0] == "feature"
            and cv.canvas.itemcget(item, "state") != "hidden"]


def test_the_view_draws_the_scenario_terrain_and_the_hint_says_where_it_is_edited():
    path = ROOT / "examples" / "kerb.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        pump(app.root, 0.2)
        hint = app.view.canvas3d.hover_var.get()
        assert "terrain: 1 feature (Terrain tab)" in hint and "does not draw" not in hint
        assert len(feature_items(app)) == 5  # the kerb's top, two risers, two sides
        app.doc.load(load_scenario(ROOT / "examples" / "walk.json"))
        pump(app.root, 0.2)
        assert "terrain" not in app.view.canvas3d.hover_var.get()
        assert feature_items(app) == []
