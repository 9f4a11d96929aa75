"""The Terrain tab: each example's terrain built from flat ground with the tab's own
widgets (the kind chosen, "add", a value typed in each field) equals the example file's;
a refused value shows under its field in the file reader's words; the list's buttons,
the presets and Edit › Undo; the tab whole in the side panel on a laptop screen; and
"stand on terrain" in the Motion tab."""

from __future__ import annotations

from pathlib import Path

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.terrain import KINDS  # noqa: E402
from test_layout import descendants  # noqa: E402
from test_messages import in_tab_view, near  # noqa: E402
from test_window import pump, running_app, show_tab, type_in  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ("kerb", "stairs", "ramp", "gap")


@pytest.fixture
def app(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    with running_app("thread", "1346x678+0+0") as a:
        yield a


def click(button) -> None:
    button.invoke()


def build(app, terrain) -> None:
    """``terrain`` typed into the tab, feature by feature, as a user would."""
    tf = app.terrain_form
    show_tab(tf.frame)
    type_in(tf.smoothing, f"{terrain.edge_smoothing:g}")
    for i, f in enumerate(terrain.features):
        tf.kind_var.set(f.kind)
        click(tf.add_button)
        pump(app.root, 0.05)
        assert tf.selected == i and len(app.doc.terrain.features) == i + 1
        for spec in type(f).FIELDS:
            value = getattr(f, spec.key)
            for index, v in (enumerate(value) if isinstance(value, tuple) else [(None, value)]):
                field = tf.fields[(spec.key, index)]
                type_in(field, f"{v:g}")
                assert not field.error, field.error
        pump(app.root, 0.02)


@pytest.mark.parametrize("name", EXAMPLES)
def test_each_example_terrain_built_in_the_tab_equals_the_file(app, name):
    want = load_scenario(ROOT / "examples" / f"{name}.json").terrain
    assert app.doc.terrain.is_flat
    build(app, want)
    assert app.doc.terrain == want
    assert app.doc.to_dict()["terrain"] == load_scenario(ROOT / "examples" / f"{name}.json").to_dict()["terrain"]
    lines = app.terrain_form.listbox.get(0, "end")
    assert [ln.split()[1] for ln in lines] == [f.kind for f in want.features]
    # Each edit was one step: undoing them all brings flat ground back.
    while app.doc.undo_label:
        app.undo()
    assert app.doc.terrain.is_flat and app.terrain_form.listbox.size() == 0


def test_a_refused_value_shows_under_its_field_in_the_file_reader_words(app):
    tf = app.terrain_form
    tf.kind_var.set("stairs")
    click(tf.add_button)
    pump(app.root, 0.1)
    before = app.doc.terrain
    f = tf.fields[("count", None)]
    type_in(f, "2.5")
    pump(app.root, 0.2)
    assert f.error.startswith("terrain.features[0].count: expected a whole number from 1 to 100, got 2.5")
    assert f.error in tf.messages.get() and near(f, tf.messages) and in_tab_view(app, tf.messages.label)
    assert app.doc.terrain == before
    assert f in app.refused_fields()
    type_in(tf.fields[("start", 1)], "x")
    pump(app.root, 0.1)
    assert "terrain.features[0].start: 'x' is not a number" in tf.messages.get()
    type_in(tf.smoothing, "-1")
    assert tf.smoothing.error.startswith("terrain.edge_smoothing: expected a number ≥ 0 (m), got -1")


def test_duplicate_delete_reorder_presets_and_undo(app):
    tf = app.terrain_form
    for kind in ("box", "gap"):
        tf.kind_var.set(kind)
        click(tf.add_button)
    pump(app.root, 0.05)
    assert [f.kind for f in app.doc.terrain.features] == ["box", "gap"] and tf.selected == 1
    click(tf.buttons["up"])
    assert [f.kind for f in app.doc.terrain.features] == ["gap", "box"] and tf.selected == 0
    assert tf.buttons["up"].instate(["disabled"])
    click(tf.buttons["duplicate"])
    assert [f.kind for f in app.doc.terrain.features] == ["gap", "gap", "box"] and tf.selected == 1
    click(tf.buttons["delete"])
    click(tf.buttons["delete"])
    assert [f.kind for f in app.doc.terrain.features] == ["gap"]
    assert app.doc.undo_label == "delete feature 2"
    tf.preset_var.set("stairs")
    click(tf.preset_button)
    assert [f.kind for f in app.doc.terrain.features] == ["stairs", "box"]
    assert app.doc.undo_label == "terrain preset stairs"
    assert tf.fields[("rise", None)].var.get() == "0.05"
    app.undo()
    assert [f.kind for f in app.doc.terrain.features] == ["gap"]
    click(tf.clear_button)
    assert app.doc.terrain.is_flat and "flat ground" in tf.title_var.get()
    assert tuple(tf.kind_box.cget("values")) == tuple(KINDS) == ("box", "stairs", "ramp", "gap")


@pytest.mark.parametrize("geometry", ["1346x678+0+0", "1024x612+0+0"])
def test_the_terrain_tab_is_whole_in_the_side_panel(tmp_path, monkeypatch, geometry):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    with running_app("thread", geometry) as app:
        tf = app.terrain_form
        tf.preset_var.set("stairs")
        click(tf.preset_button)  # a stairs' form: the most fields of any kind
        app.side.select(app.side_tabs["Terrain"])
        pump(app.root, 0.3)
        side = app.side_frame
        right = side.winfo_rootx() + side.winfo_width()
        shown = 0
        for w in descendants(tf.frame):
            if not w.winfo_ismapped() or w.winfo_class() not in ("TLabel", "TEntry", "TCombobox", "TButton",
                                                                  "Listbox"):
                continue
            what = (w.winfo_class(), w.cget("text") if w.winfo_class() in ("TLabel", "TButton") else "")
            assert w.winfo_rootx() + w.winfo_width() <= right, what
            assert w.winfo_width() >= w.winfo_reqwidth() - 1 or w.winfo_class() == "Listbox", what
            shown += 1
        assert shown > 20


def test_stand_on_terrain_sets_the_pose_z_over_the_terrain_under_it(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    path = ROOT / "examples" / "stairs.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        mf = app.motion_form
        type_in(mf.fields["final.pz"], "0.3")
        pump(app.root, 0.05)
        assert app.doc.final.position[2] == 0.3
        mf.stand_buttons["final"].invoke()
        assert app.doc.final.position[2] == pytest.approx(0.15 + app.doc.model.stand_height)
        assert mf.fields["final.pz"].var.get() == "0.57"
        assert app.doc.undo_label == "final: stand on terrain"
        mf.stand_buttons["initial"].invoke()  # already standing: no edit
        assert app.doc.undo_label == "final: stand on terrain"


def drag(canvas, a, b, steps=5) -> None:
    canvas.event_generate("<ButtonPress-1>", x=int(a[0]), y=int(a[1]))
    for k in range(1, steps + 1):
        x = a[0] + (b[0] - a[0]) * k / steps
        y = a[1] + (b[1] - a[1]) * k / steps
        canvas.event_generate("<B1-Motion>", x=int(x), y=int(y), state=0x100)
    canvas.event_generate("<ButtonRelease-1>", x=int(b[0]), y=int(b[1]), state=0x100)


def test_in_the_top_view_a_feature_drags_and_its_dots_resize_it_each_one_undo_step(tmp_path, monkeypatch):
    from quadruped_gui.gui.terrain_edit import handles
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))
    path = ROOT / "examples" / "kerb.json"
    with running_app("thread", "1346x678+0+0", load_scenario(path), str(path)) as app:
        cv, td = app.view.canvas3d, app.view.terrain_drag
        pump(app.root, 0.2)
        assert not td.active and not td._dots  # the 3D camera: the view's own drag
        app.view.look_from("top")
        cv.draw()
        pump(app.root, 0.1)
        assert td.active and set(td._dots) == {(0, "length"), (0, "width")}
        box = app.doc.terrain.features[0]
        centre = cv.screen_of((2.5, 0.3, 0.0))  # on the box, away from the goal marker at its centre
        one_m = cv.screen_of((3.0, 0.3, 0.0))  # half a metre along +x
        before = app.doc.terrain
        drag(cv.canvas, centre, one_m)
        moved = app.doc.terrain.features[0]
        assert moved.center[0] == pytest.approx(3.5, abs=0.05) and moved.center[1] == pytest.approx(1.0, abs=0.05)
        assert moved.size == box.size and app.doc.undo_label == "move feature 1" and not app.doc.merging
        app.undo()
        assert app.doc.terrain == before
        cv.draw()
        far = cv.screen_of((*handles(box)["length"], 0.0))
        longer = cv.screen_of((handles(box)["length"][0] + 0.4, 1.0, 0.0))
        drag(cv.canvas, far, longer)
        f = app.doc.terrain.features[0]
        assert f.size[0] == pytest.approx(2.4, abs=0.05) and f.center[0] - f.size[0] / 2 == pytest.approx(2.0, abs=1e-3)
        assert app.doc.undo_label == "resize feature 1"
        app.undo()
        assert app.doc.terrain == before
