"""The scenario key ``terrain`` (quadruped_gui/terrain/format.py): the examples read and
write back exactly, and every bad value is refused naming its path."""

import json

import pytest

from terrains import CANONICAL, EXAMPLES, ISSUE_BLOCK
from quadruped_gui.errors import InputError
from quadruped_gui.terrain import FLAT, Box, Gap, Stairs, Terrain, terrain_from_dict, terrain_to_dict


@pytest.mark.parametrize("name", sorted(CANONICAL))
def test_an_example_reads_and_writes_back_exactly(name):
    d = CANONICAL[name]
    t = terrain_from_dict(json.loads(json.dumps(d)))
    assert terrain_to_dict(t) == d
    assert terrain_from_dict(json.loads(json.dumps(terrain_to_dict(t)))) == t


def test_the_issue_block_reads_with_the_gap_default_depth_and_writes_every_key():
    t = terrain_from_dict(ISSUE_BLOCK)
    assert [f.kind for f in t.features] == ["box", "stairs", "ramp", "gap"]
    assert t.features[3] == Gap(start=(1.9, 1.0), width=3.0, length=0.2, depth=1.0)
    assert t.features[1] == Stairs(start=(1.8, 1.0), width=3.0, run=0.35, rise=0.05, count=3)
    written = terrain_to_dict(t)
    assert written["features"][3] == {**ISSUE_BLOCK["features"][3], "depth": 1.0}
    assert terrain_from_dict(written) == t and terrain_to_dict(terrain_from_dict(written)) == written


def test_defaults_fill_missing_optional_keys():
    t = terrain_from_dict({"features": [{"kind": "box", "center": [0, 0], "size": [1, 1], "height": 0.1}]})
    assert t == Terrain(0.02, (Box(center=(0.0, 0.0), size=(1.0, 1.0), height=0.1, yaw_deg=0.0),))
    assert terrain_from_dict({}) == FLAT and FLAT.is_flat


def box(**change):
    return {"kind": "box", "center": [3.25, 1.0], "size": [2.5, 3.0], "height": 0.08, **change}


def stairs(**change):
    return {"kind": "stairs", "start": [1.8, 1.0], "width": 3.0, "run": 0.35, "rise": 0.05, "count": 3, **change}


BAD = [
    ({"features": [box(), box(size=[2.5])]},
     "terrain.features[1].size: expected two positive numbers [x, y] in m, got [2.5]"),
    ({"features": [box(size=[2.5, -1.0])]},
     "terrain.features[0].size: expected two positive numbers [x, y] in m, got [2.5, -1.0]"),
    ({"features": [box(kind="volcano")]}, "terrain.features[0].kind: unknown kind 'volcano' (box, stairs, ramp, gap)"),
    ({"features": [{"center": [0, 0]}]}, "terrain.features[0].kind: missing (box, stairs, ramp, gap)"),
    ({"features": [stairs(count=0)]}, "terrain.features[0].count: expected a whole number from 1 to 100, got 0"),
    ({"features": [stairs(count=2.5)]}, "terrain.features[0].count: expected a whole number from 1 to 100, got 2.5"),
    ({"features": [stairs(rise="high")]}, "terrain.features[0].rise: expected a number (m), got 'high'"),
    ({"features": [stairs(rise=True)]}, "terrain.features[0].rise: expected a number (m), got True"),
    ({"features": [stairs(run=float("nan"))]}, "terrain.features[0].run: expected a positive number (m), got nan"),
    ({"features": [stairs(start=[1, "a"])]}, "terrain.features[0].start: expected two numbers [x, y] in m, got [1, 'a']"),
    ({"edge_smoothing": -0.01, "features": []}, "terrain.edge_smoothing: expected a number ≥ 0 (m), got -0.01"),
    ({"features": [box(heigth=0.1)]},
     "terrain.features[0].heigth: unknown key (did you mean terrain.features[0].height?)"),
    ({"features": [box(colour="red")]},
     "terrain.features[0].colour: unknown key (expected one of kind, center, size, height, yaw_deg)"),
    ({"smoothing": 0.02}, "terrain.smoothing: unknown key (did you mean terrain.edge_smoothing?)"),
    ({"features": [{"kind": "gap", "start": [0, 0], "width": 1.0}]},
     "terrain.features[0].length: missing (gap needs start, width, length)"),
    ({"features": [{"kind": "gap", "start": [0, 0], "width": 1.0, "length": 0.2, "depth": 0}]},
     "terrain.features[0].depth: expected a positive number (m), got 0"),
    ({"features": {"kind": "box"}}, "terrain.features: expected a list of features, got {'kind': 'box'}"),
    ({"features": [3]}, "terrain.features[0]: expected an object, got 3"),
    ([], "terrain: expected an object, got []"),
]


@pytest.mark.parametrize("d, message", BAD, ids=[m.split(":")[0] + " " + m.split(": ")[1][:24] for _, m in BAD])
def test_a_bad_terrain_is_refused_naming_its_path(d, message):
    with pytest.raises(InputError) as e:
        terrain_from_dict(d)
    assert str(e.value) == message


def test_the_path_is_the_callers():
    with pytest.raises(InputError, match=r"^scenario\.terrain\.features\[0\]\.count: "):
        terrain_from_dict({"features": [stairs(count=-1)]}, path="scenario.terrain")


def test_a_feature_built_in_code_is_checked_like_the_file():
    with pytest.raises(InputError, match=r"^width: expected a positive number \(m\), got -1"):
        Gap(start=(0.0, 0.0), width=-1, length=0.2)
    with pytest.raises(InputError, match=r"^features\[0\]: expected a feature"):
        Terrain(0.02, ({"kind": "box"},))
