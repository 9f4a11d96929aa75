"""The Terrain tab's edits, display-free: each an undoable document edit that puts the
plan out of date, a typed value refused in the file reader's words, the presets sized to
the robot, a pose stood on the terrain, and the features dragged and resized."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from quadruped_gui.errors import InputError
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.gui import terrain_edit as te
from quadruped_gui.gui.document import Document
from quadruped_gui.srbd import Model
from quadruped_gui.terrain import FLAT, Box, Gap, Ramp, Stairs, Terrain, terrain_from_dict, terrain_to_dict

ROOT = Path(__file__).resolve().parents[1]
STAIRS = load_scenario(ROOT / "examples" / "stairs.json")


def fake_result(scenario_dict, n=5):
    x = np.zeros((n, 25))
    x[:, 6] = 1.0
    return {"status": "optimal", "t": np.linspace(0, 1, n).tolist(), "x": x.tolist(),
            "contact": np.ones((n, 4), bool).tolist(), "scenario": scenario_dict}


def test_a_terrain_edit_is_one_undo_step_and_puts_the_plan_out_of_date():
    doc = Document()
    seen = []
    doc.subscribe(seen.append)
    sent = doc.to_dict()
    doc.set_plan(fake_result(sent), sent)
    assert doc.plan_current
    kerb = Terrain(0.02, te.preset("kerb", doc.model, (1, 1), (2, 1)))
    assert doc.set_terrain(kerb, "terrain preset kerb")
    assert {"terrain", "plan", "history", "file"} <= seen[-1]
    assert doc.terrain == kerb and doc.modified and not doc.plan_current
    assert doc.undo_label == "terrain preset kerb"
    assert doc.to_dict()["terrain"] == terrain_to_dict(kerb)
    assert not doc.set_terrain(kerb)  # no change: no step
    doc.set_terrain(te.with_part(kerb, 0, "height", None, "0.1"), "terrain feature 1 height")
    assert doc.terrain.features[0].height == 0.1
    doc.undo()
    assert doc.terrain == kerb
    doc.undo()
    assert doc.terrain == FLAT and doc.plan_current and not doc.modified
    doc.redo()
    doc.redo()
    assert doc.terrain.features[0].height == 0.1 and not doc.plan_current
    with pytest.raises(TypeError):
        doc.set_terrain(terrain_to_dict(kerb))


def test_a_drag_of_a_feature_is_one_undo_step():
    doc = Document(STAIRS)
    t0 = doc.terrain
    for dx in (0.1, 0.2, 0.3):
        doc.set_terrain(te.replace_feature(t0, 1, te.dragged(t0.features[1], "move", (0, 0), (dx, 0))),
                        "move feature 2", merge=("drag", 1))
    doc.end_merge()
    assert doc.terrain.features[1].center == pytest.approx((4.35, 1.0))
    doc.undo()
    assert doc.terrain == t0 and doc.undo_label is None


def file_message(d: dict) -> str:
    with pytest.raises(InputError) as e:
        terrain_from_dict(d)
    return str(e.value)


@pytest.mark.parametrize("i, key, index, text, value", [
    (0, "count", None, "0", 0), (0, "count", None, "2.5", 2.5), (0, "run", None, "-0.3", -0.3),
    (1, "size", 0, "-2", None), (0, "width", None, "0", 0), (1, "height", None, "inf", None)])
def test_a_refused_value_reads_as_the_file_reader_says_it(i, key, index, text, value):
    t = STAIRS.terrain
    with pytest.raises(InputError) as e:
        te.with_part(t, i, key, index, text)
    msg = str(e.value)
    assert msg.startswith(f"terrain.features[{i}].{key}: ")
    if index is not None:
        d = terrain_to_dict(t)
        d["features"][i][key][index] = json.loads(text)  # as the file would hold it
        assert msg == file_message(d)
    elif value is not None:
        d = terrain_to_dict(t)
        d["features"][i][key] = value
        assert msg == file_message(d)


def test_text_that_is_no_number_and_a_negative_smoothing_are_refused_naming_the_key():
    t = STAIRS.terrain
    with pytest.raises(InputError, match=r"^terrain\.features\[0\]\.rise: 'abc' is not a number$"):
        te.with_part(t, 0, "rise", None, "abc")
    with pytest.raises(InputError) as e:
        te.with_smoothing(t, "-0.01")
    assert str(e.value) == file_message({"edge_smoothing": -0.01, "features": []})
    assert te.with_smoothing(t, "0,05").edge_smoothing == 0.05  # a comma as the decimal mark


def test_list_edits_add_duplicate_delete_reorder():
    t = STAIRS.terrain
    g = te.new_feature("gap", Model())
    t2 = te.added(t, g)
    assert t2.features == t.features + (g,)
    d = te.duplicated(t2, 0)
    assert d.features[:2] == (t.features[0], t.features[0]) and len(d.features) == 4
    assert te.deleted(t2, 1).features == (t.features[0], g)
    assert te.reordered(t2, 2, 0).features == (g, t.features[0], t.features[1])
    assert te.reordered(te.reordered(t2, 0, 2), 2, 0) == t2


@pytest.mark.parametrize("name", te.PRESETS)
def test_every_preset_is_a_valid_terrain_that_reads_back_equal(name):
    feats = te.preset(name, Model(), (1.0, 1.0), (3.0, 1.0))
    t = Terrain(0.02, feats)
    assert terrain_from_dict(json.loads(json.dumps(terrain_to_dict(t)))) == t
    assert all(min(f.u_extent[0], 0) < 1e9 for f in feats)
    x0 = min(f.edges()[:, :, 0].min() for f in feats)
    assert x0 > 1.0 + 0.5 * Model().body_size[0]  # ahead of the start's body


def test_the_robot_sized_presets_follow_the_leg_height_and_the_body_length_and_face_the_goal():
    small = Model().replace(leg_height=0.168)
    big = Model()
    kerb_small, kerb_big = te.preset("kerb", small)[0], te.preset("kerb", big)[0]
    assert kerb_big.height == pytest.approx(0.08) and kerb_small.height == pytest.approx(0.04)
    stairs = te.preset("stairs", big)
    assert isinstance(stairs[0], Stairs) and stairs[0].rise == pytest.approx(0.05) and stairs[0].count == 3
    assert stairs[1].height == pytest.approx(3 * stairs[0].rise)  # the landing at the top step's height
    land = stairs[1]
    assert land.center[0] - land.size[0] / 2 == pytest.approx(stairs[0].start[0] + 3 * stairs[0].run)
    ramp = te.preset("ramp with plateau", big)
    assert isinstance(ramp[0], Ramp) and ramp[1].height == ramp[0].rise
    assert isinstance(te.preset("gap", big)[0], Gap)
    towr = te.preset("TOWR block", big)[0]
    assert towr.height == pytest.approx(0.5 * big.leg_height / te.TOWR_LEG_HEIGHT, abs=1e-3)
    up = te.preset("stairs", big, (1.0, 1.0), (1.0, 3.0))[0]  # the goal along +y
    assert up.direction_deg == pytest.approx(90.0) and up.start[0] == pytest.approx(1.0) and up.start[1] > 1.5
    slope = Terrain(0.02, te.preset("TOWR slope", big, (0.0, 0.0), (1.0, 0.0)))
    k = big.leg_height / te.TOWR_LEG_HEIGHT
    h = slope.height(np.array([0.5, 1.0 * k + 0.5 * k, 2.0 * k, 2.5 * k, 3.5 * k]), np.zeros(5))
    assert h == pytest.approx([0, 0.35 * k, 0.7 * k, 0.35 * k, 0], abs=5e-3)  # the top blended (a kink)


def test_stand_on_terrain_puts_the_pose_its_nominal_height_over_the_ground_under_its_feet():
    m = STAIRS.model
    t = STAIRS.terrain
    assert te.stand_height(m, t, (3.5, 1.0, 0.3), (1, 0, 0, 0)) == pytest.approx(0.15 + m.stand_height)
    assert te.stand_height(m, t, (1.0, 1.0, 0.9), (1, 0, 0, 0)) == pytest.approx(m.stand_height)
    gap = load_scenario(ROOT / "examples" / "gap.json")
    # The body over the gap: its feet beside it stand on the ground at 0.
    assert te.stand_height(m, gap.terrain, (2.4, 1.0, 0.9), (1, 0, 0, 0)) == pytest.approx(m.stand_height)


def test_a_drag_moves_a_feature_and_its_handles_resize_it_keeping_the_start_edge():
    box = Box((3.0, 1.0), (2.0, 3.0), 0.08, 0.0)
    hs = te.handles(box)
    assert hs["move"] == pytest.approx((3.0, 1.0)) and hs["length"] == pytest.approx((4.0, 1.0))
    assert hs["width"] == pytest.approx((3.0, 2.5))
    moved = te.dragged(box, "move", (3.0, 1.0), (3.5, 0.5))
    assert moved.center == pytest.approx((3.5, 0.5)) and moved.size == box.size
    longer = te.dragged(box, "length", hs["length"], (4.5, 1.2))
    assert longer.size == pytest.approx((2.5, 3.0)) and longer.center[0] - 1.25 == pytest.approx(2.0)
    wider = te.dragged(box, "width", hs["width"], (3.0, 3.0))
    assert wider.size == pytest.approx((2.0, 3.5)) and wider.center[1] - 1.75 == pytest.approx(-0.5)
    turned = Stairs((2.0, 1.0), 3.0, 0.35, 0.05, 3, 90.0)
    longer = te.dragged(turned, "length", te.handles(turned)["length"], (2.0, 1.0 + 3 * 0.35 + 0.3))
    assert longer.run == pytest.approx(0.45) and longer.start == turned.start
    wider = te.dragged(turned, "width", te.handles(turned)["width"], (2.0 - 1.5 - 0.25, 1.5))
    assert wider.width == pytest.approx(3.5)
    tiny = te.dragged(box, "length", hs["length"], (0.0, 1.0))
    assert tiny.size[0] == pytest.approx(0.01)


def test_describe_names_the_kind_and_its_size():
    assert te.describe(0, STAIRS.terrain.features[0]) == "1  stairs 3 × 0.35 m, rise 0.05 m at (2, 1)"
    assert te.describe(1, Box((1, 2), (1, 1), -0.1)).startswith("2  box 1 × 1 m, pit 0.1 m")
    assert math.isfinite(len(te.field_parts("box")))
    assert [p[:2] for p in te.field_parts("box")][:2] == [("center", 0), ("center", 1)]


def test_the_handles_sit_on_the_features_top_and_the_pointer_meets_the_ground_drawn():
    from quadruped_gui.gui.goal_marker import ground_point
    from quadruped_gui.scene.scene3d import View, project
    t = STAIRS.terrain  # three steps of 5 cm from x = 2, then a 15 cm landing box
    stairs, landing = te.handle_points(t, 0), te.handle_points(t, 1)
    assert stairs["length"] == pytest.approx((3.05, 1.0, 0.15))  # the top step's far edge
    assert stairs["width"] == pytest.approx((2.525, 2.5, 0.10))  # the middle step's side
    assert landing["length"] == pytest.approx((5.05, 1.0, 0.15)) and landing["width"][2] == pytest.approx(0.15)
    assert landing["move"] == pytest.approx((4.05, 1.0, 0.15))
    gap = load_scenario(ROOT / "examples" / "gap.json").terrain
    assert all(p[2] == pytest.approx(0.0) for p in te.handle_points(gap, 0).values())  # on its rim
    # A steep, close top camera: the pointer over the landing meets its top, not z = 0.
    view = View(azimuth=0.0, elevation=90.0, zoom=400.0, target=(3.5, 1.0, 0.0), distance=4.0)
    m = view.matrix(800, 600)
    (u, v), = project(m, np.array([[4.6, 1.8, 0.15]]))[0]
    p = te.surface_point(t, lambda z: ground_point(m, u, v, z))
    assert p == pytest.approx((4.6, 1.8, 0.15), abs=1e-9)
    flat = ground_point(m, u, v, 0.0)
    assert np.hypot(*(flat[:2] - p[:2])) > 0.03  # where the old drag took it
