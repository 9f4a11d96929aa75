"""The terrain as the 3D view draws it (display-free): each feature's faces (tops,
risers, the faces along its sides, a gap's hole), their paint order between the ground's
grid and the marks on it, and the contact marks on the tread a foot stands on."""

from pathlib import Path

import numpy as np
import pytest

from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.scene.scene3d import GROUND, SPACE, RobotPose, View, paint_order, project, robot_scene, static_scene
from quadruped_gui.scene.terrain_scene import GAP_FILL, terrain_scene
from quadruped_gui.srbd import Model
from quadruped_gui.terrain import Box, Terrain

ROOT = Path(__file__).resolve().parents[1]


def faces(terrain):
    pts, prims = terrain_scene(terrain)
    return pts, {p.key[2:]: p for p in prims}


def test_a_box_has_its_top_two_risers_and_two_side_faces_down_to_the_ground():
    pts, prims = faces(Terrain(0.02, (Box((3.0, 1.0), (2.0, 3.0), 0.08),)))
    assert set(prims) == {("top", 0), ("riser", 0), ("riser", 1), ("side-", 0), ("side+", 0)}
    top = pts[list(prims[("top", 0)].idx)]
    assert top[:, 2] == pytest.approx(0.08) and top[:, 0].min() == pytest.approx(2.0, abs=0.01)
    for side, y in (("side-", -0.5), ("side+", 2.5)):
        quad = pts[list(prims[(side, 0)].idx)]
        assert quad[:, 1] == pytest.approx(y, abs=0.01)
        assert sorted(np.round(quad[:, 2], 3)) == [0, 0, 0.08, 0.08]
    assert all(p.layer == GROUND and p.kind == "polygon" for p in prims.values())


def test_stairs_have_a_tread_and_a_riser_per_step_and_a_ramp_sloped_side_faces():
    s = load_scenario(ROOT / "examples" / "stairs.json").terrain
    pts, prims = terrain_scene(s)
    stairs = [p for p in prims if p.key[1] == 0]
    treads = [p for p in stairs if p.key[2] == "top"]
    assert len(treads) == 3
    assert [round(float(pts[list(p.idx)][:, 2].mean()), 3) for p in treads] == [0.05, 0.1, 0.15]
    assert len([p for p in stairs if p.key[2] == "riser"]) == 3  # the top step meets the landing: no riser
    r = load_scenario(ROOT / "examples" / "ramp.json").terrain
    pts, prims = faces(Terrain(r.edge_smoothing, r.features[:1]))
    side = pts[list(prims[("side-", 0)].idx)]
    assert sorted(np.round(side[:, 2], 2)) == [0, 0, 0, 0.15]  # a triangle: from 0 at the start to the rise


def test_a_gap_is_a_dark_hole_at_ground_level():
    g = load_scenario(ROOT / "examples" / "gap.json").terrain
    pts, prims = faces(g)
    assert set(prims) == {("hole",)}
    hole = prims[("hole",)]
    assert hole.style["fill"] == GAP_FILL and pts[list(hole.idx)][:, 2] == pytest.approx(0.0)


def test_the_features_paint_over_the_grid_far_to_near_and_under_the_contact_marks_and_the_robot():
    t = load_scenario(ROOT / "examples" / "stairs.json").terrain
    spts, sprims = static_scene((10, 5, 5), True)
    tpts, tprims = terrain_scene(t, start=len(spts))
    model = Model()
    feet = model.stance((3.5, 1.0, 0.57), (1, 0, 0, 0))
    feet[:, 2] = 0.15
    robot = RobotPose((3.5, 1.0, 0.57), (1, 0, 0, 0), tuple(map(tuple, feet)), (True,) * 4)
    rpts, rprims = robot_scene(model, [robot], True, False, start=len(spts) + len(tpts))
    pts = np.vstack([spts, tpts, rpts])
    prims = sprims + tprims + rprims
    view = View(azimuth=-35, elevation=22, target=(3, 1, 0), distance=12, zoom=120)
    _, depth = project(view.matrix(800, 600), pts)
    order = [prims[n] for n in paint_order(prims, depth, True)]
    heads = [p.key[0] for p in order]
    first_feature, last_feature = heads.index("feature"), len(heads) - 1 - heads[::-1].index("feature")
    assert all(h in ("terrain", "grid", "axis", "axis-label", "tick") for h in heads[:first_feature])
    assert all(h == "feature" for h in heads[first_feature:last_feature + 1])
    marks = [n for n, p in enumerate(order) if p.key[:3] == (("robot", 0, "contact"))]
    assert len(marks) == 4 and min(marks) > last_feature
    assert all(p.layer == SPACE for p in order[max(marks) + 1:])
    d = [float(np.mean(depth[list(p.idx)])) for p in order[first_feature:last_feature + 1]]
    assert all(a >= b - 1e-9 for a, b in zip(d, d[1:]))  # far to near
    # The contact marks lie on the landing the feet stand on, not at z = 0.
    mark_z = [pts[order[n].idx[0], 2] for n in marks]
    assert mark_z == pytest.approx([0.15] * 4)
