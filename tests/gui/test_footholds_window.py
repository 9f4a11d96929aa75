"""The plan's footholds in the window: the 3D view's "footholds" overlay (a mark per
contact run on the terrain, their landing times in a close top camera, the hover
readout), the gait grid's badges of the feature each stance run stands on, and the
Terrain tab's dots drawn and dragged at a raised feature's top height in the top camera."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from plans import raw, solved_terrain_result  # noqa: E402
from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.gui.foothold_marks import TAG  # noqa: E402
from quadruped_gui.gui.terrain_edit import handle_points  # noqa: E402
from quadruped_gui.scene.scene3d import View  # noqa: E402
from quadruped_gui.scene.sampler import plan_footholds  # noqa: E402
from quadruped_gui.files.results import validate_result  # noqa: E402
from test_terrain_tab import drag  # noqa: E402
from test_window import pump, running_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def kerb_app(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    with running_app("thread", "1346x678+0+0") as a:
        a.doc.open_result(raw(solved_terrain_result()), "kerb.result.json")
        pump(a.root, 0.2)
        yield a


def items(cv, kind):
    return {key: item for key, item in cv._items.items() if key[:2] == ("overlay", kind)}


def centre(canvas, item):
    x0, y0, x1, y1 = canvas.coords(item)
    return (x0 + x1) / 2.0, (y0 + y1) / 2.0


def test_the_footholds_overlay_marks_every_foothold_on_the_terrain_and_its_time_close_up(kerb_app):
    app = kerb_app
    v, cv = app.view, app.view.canvas3d
    footholds, _ = plan_footholds(validate_result(solved_terrain_result()))
    terrain = app.doc.terrain
    app.replay_bar.seek(0.6)
    assert not items(cv, "foothold")
    labels = [v.overlay_menu.entrycget(i, "label") for i in range(v.overlay_menu.index("end") + 1)]
    v.overlay_menu.invoke(labels.index("footholds (where each foot stands)"))
    assert v.overlays_on == ("footholds",)
    marks = items(cv, "foothold")
    assert len(marks) == len(footholds)
    for n, f in enumerate(footholds):
        z = float(terrain.height(*f.position[:2]))
        u, w = cv.screen_of((f.position[0], f.position[1], z))
        assert centre(cv.canvas, marks[("overlay", "foothold", n)]) == pytest.approx((u, w), abs=0.2)
    # Close up in the top camera: the landing times beside the marks, and the hover readout.
    app.view.look_from("top")
    cv.set_view(View(azimuth=0.0, elevation=90.0, zoom=700.0, target=(1.8, 1.0, 0.0), distance=12.0))
    cv.draw()
    times = items(cv, "foothold-time")
    assert len(times) >= 4 and all(cv.canvas.type(i) == "text" for i in times.values())
    assert {cv.canvas.itemcget(i, "text") for i in times.values()} >= {"0"}
    on_kerb = next(n for n, f in enumerate(footholds) if f.feature == 0)
    u, w = centre(cv.canvas, marks[("overlay", "foothold", on_kerb)])
    readout = cv.hover_text(u, w)
    assert readout.startswith(footholds[on_kerb].words()) and "on 1 box" in readout and "z = 0.080" in readout
    v.set_overlay("footholds", False)
    assert not items(cv, "foothold") and not items(cv, "foothold-time")


def test_the_gait_grid_badges_the_stance_runs_that_stand_on_a_feature(kerb_app):
    app = kerb_app
    gp, fm = app.grid_panel, app.foothold_marks
    footholds, _ = plan_footholds(validate_result(solved_terrain_result()))
    on = [f for f in footholds if f.feature >= 0]
    assert on and len(on) < len(footholds)
    texts = gp.canvas.find_withtag(f"{TAG}-text")
    assert len(texts) == len(on) and {gp.canvas.itemcget(i, "text") for i in texts} == {"1"}
    leg, slot, _ = fm.marks()[0]
    assert "foothold on 1 box" in gp.describe(leg, slot)
    x, y = gp.cell_centre(leg, slot)
    bx0, by0, bx1, by1 = gp.canvas.bbox(texts[0])
    cell = gp.canvas.bbox(gp._cell_items[(on[0].leg, fm.marks()[0][1])])
    assert cell[0] <= bx0 and bx1 <= cell[2] and cell[1] <= by0 and by1 <= cell[3]  # inside the run's first cell
    gp.set_zoom(3.0)  # a rebuild draws them again
    assert len(gp.canvas.find_withtag(f"{TAG}-text")) == len(on)
    app.doc.set_cells(np.ones_like(app.doc.cells))  # an edit: the plan is out of date, the badges go
    assert not app.doc.plan_current and not gp.canvas.find_withtag(TAG)
    app.undo()
    assert app.doc.plan_current and len(gp.canvas.find_withtag(f"{TAG}-text")) == len(on)


def test_the_dots_of_a_raised_feature_sit_on_its_top_and_drag_at_its_height(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    path = ROOT / "examples" / "stairs.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        cv, td = app.view.canvas3d, app.view.terrain_drag
        pump(app.root, 0.2)
        # A close, steep top camera: the perspective shows a 15 cm top well apart from z = 0
        # (the drags below land within 4 mm; taken at z = 0 they would be 1–1.6 cm off).
        cv.set_view(View(azimuth=0.0, elevation=90.0, zoom=300.0, target=(3.6, 1.0, 0.0), distance=3.0))
        cv.draw()
        pump(app.root, 0.1)
        assert td.active
        hp = handle_points(app.doc.terrain, 1)  # the landing, 15 cm high
        for name in ("length", "width"):
            dot = td._dots[(1, name)]
            assert centre(cv.canvas, dot) == pytest.approx(cv.screen_of(hp[name]), abs=0.2)
            assert np.hypot(*np.subtract(cv.screen_of(hp[name]), cv.screen_of((*hp[name][:2], 0.0)))) > 3
        x, y, z = hp["length"]
        drag(cv.canvas, cv.screen_of(hp["length"]), cv.screen_of((x + 0.3, y, z)))
        f = app.doc.terrain.features[1]
        assert f.size[0] == pytest.approx(2.3, abs=4e-3) and app.doc.undo_label == "resize feature 2"
        app.undo()
        # A move of the landing grabbed on its top: its centre follows the pointer there.
        cv.draw()
        drag(cv.canvas, cv.screen_of((3.4, 1.6, 0.15)), cv.screen_of((3.6, 1.4, 0.15)))
        f = app.doc.terrain.features[1]
        assert f.center == pytest.approx((4.25, 0.8), abs=4e-3) and app.doc.undo_label == "move feature 2"
