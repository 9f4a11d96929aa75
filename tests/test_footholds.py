"""The plan's footholds (one per contact run, where the plan holds the foot) and the
overlays on the terrain: the footholds' marks, the CoM's ground projection and the support
polygon lie on the terrain's surface, not at z = 0 (display-free)."""

import numpy as np
import pytest

from plans import solved_terrain_result
from terrains import GAP, KERB, STAIRS
from quadruped_gui.files.results import validate_result
from quadruped_gui.outputs.animate import Replay, parse_overlays
from quadruped_gui.schedule.contacts import contact_runs, planted_feet, planted_knot
from quadruped_gui.scene import scene3d
from quadruped_gui.scene.sampler import overlay_state_at, plan_footholds
from quadruped_gui.scene.scene3d import (GROUND, LABEL_SPACING_PX, LEG_COLOURS, OVERLAYS, Foothold, com_projection,
                                         foothold_marks, overlay_scene, support_polygon, time_label)
from quadruped_gui.srbd import FEET, LEGS
from quadruped_gui.terrain import terrain_from_dict


@pytest.fixture(scope="module")
def kerb():
    return validate_result(solved_terrain_result())


def test_planted_feet_are_each_runs_planted_knot():
    K = 9
    feet = np.arange(K * 2 * 3, dtype=float).reshape(K, 2, 3)
    contact = np.zeros((K, 2), bool)
    contact[0:3, 0] = contact[5:7, 0] = contact[6:, 1] = True
    got = planted_feet(feet, contact)
    assert [g[:4] for g in got] == [(0, 0, 2, 0), (0, 5, 6, 5), (1, 6, 8, 8)]
    for leg, a, b, k, pos in got:
        np.testing.assert_array_equal(pos, feet[k, leg])


def test_the_footholds_are_the_plans_planted_feet_on_the_terrain(kerb):
    a = kerb["arrays"]
    x, contact, t = a["x"], a["contact"], a["t"]
    footholds, yaws = plan_footholds(kerb)
    runs = contact_runs(contact)
    assert len(footholds) == len(runs) == len(yaws) and len(runs) > 8
    terrain = kerb["scenario_obj"].terrain
    on_kerb = 0
    for f, (i, first, last) in zip(footholds, runs):
        k = planted_knot(first, last, len(t))
        assert (f.leg, f.first, f.last) == (i, first, last)
        assert (f.t_down, f.t_up) == (t[first], t[last])
        np.testing.assert_array_equal(f.position, x[k, FEET][3 * i:3 * i + 3])
        # the plan's foot stands on the surface; the kerb's footholds name it
        assert f.position[2] == pytest.approx(float(terrain.height(*f.position[:2])), abs=1e-6)
        if f.position[0] > 2.0 + 0.01:
            assert (f.feature, f.kind) == (0, "box") and "on 1 box" in f.words()
            on_kerb += 1
        elif f.position[0] < 2.0 - 0.01:
            assert f.feature == -1 and "on" not in f.words().split("s")[-1]
    assert on_kerb >= 4  # the goal stance at least
    state = overlay_state_at(kerb, 0.7)
    pts, prims = overlay_scene(kerb["scenario_obj"].model, state, ["footholds"], 1.0)
    marks = [p for p in prims if p.key[1] == "foothold"]
    assert len(marks) == len(footholds) and all(p.layer == GROUND and p.kind == "mark" for p in marks)
    for p, f in zip(marks, footholds):
        xyz = pts[p.idx[0]]
        np.testing.assert_allclose(xyz[:2], f.position[:2])
        assert xyz[2] == pytest.approx(float(terrain.height(*xyz[:2])), abs=1e-9)  # on the terrain
        assert xyz[2] == pytest.approx(f.position[2], abs=1e-6)
        assert p.style["fill"] == LEG_COLOURS[LEGS[f.leg]]  # the leg's colour, as its contact mark
        assert p.label == f.words()
    assert max(pts[p.idx[0]][2] for p in marks) == pytest.approx(0.08, abs=1e-6)  # some on the kerb's top


def test_the_com_projection_lies_on_the_terrain_under_the_com(kerb):
    stairs = terrain_from_dict(STAIRS)
    pts, prims = com_projection((3.5, 1.0, 0.57), terrain=stairs)
    mark = next(p for p in prims if p.kind == "mark")
    np.testing.assert_allclose(pts[mark.idx[0]], (3.5, 1.0, 0.15))  # the landing
    drop = next(p for p in prims if p.kind == "line")
    np.testing.assert_allclose(pts[list(drop.idx)], [(3.5, 1.0, 0.57), (3.5, 1.0, 0.15)])
    pts, prims = com_projection((2.2, 1.0, 0.45), terrain=stairs)
    assert pts[next(p for p in prims if p.kind == "mark").idx[0]][2] == pytest.approx(0.05)  # the first tread
    pts, prims = com_projection((2.4, 1.0, 0.42), terrain=terrain_from_dict(GAP))
    assert pts[next(p for p in prims if p.kind == "mark").idx[0]][2] == pytest.approx(0.0)  # over the hole: its rim
    # From a plan over the kerb: at the end the CoM is over the kerb's top.
    t_end = float(kerb["arrays"]["t"][-1])
    state = overlay_state_at(kerb, t_end)
    assert state.position[0] > 2.05
    pts, prims = overlay_scene(kerb["scenario_obj"].model, state, ["com", "support"], 1.0)
    mark = next(p for p in prims if p.key == ("overlay", "com", "mark"))
    assert pts[mark.idx[0]][2] == pytest.approx(0.08, abs=1e-6)
    poly = next(p for p in prims if p.key[:2] == ("overlay", "support"))
    corners = pts[list(poly.idx)]
    terrain = kerb["scenario_obj"].terrain
    np.testing.assert_allclose(corners[:, 2], terrain.height(corners[:, 0], corners[:, 1]), atol=1e-9)
    assert corners[:, 2].max() == pytest.approx(0.08)  # the front feet on the kerb


def test_on_flat_ground_the_projection_and_the_polygon_stay_at_zero():
    pts, prims = com_projection((1.0, 1.0, 0.4))
    assert pts[:, 2].tolist() == [0.4, 0.0, 0.0]
    feet = np.array([[1, 1, 0.1], [0, 1, 0], [1, 0, 0], [0, 0, 0]], float)
    pts, _ = support_polygon(feet, (True,) * 4)
    assert np.all(pts[:, 2] == 0.0)


def _fh(leg, t, x, y, z=0.0):
    return Foothold(leg, 0, 1, t, t + 0.2, (x, y, z))


def test_time_labels_show_where_they_fit_and_more_as_the_view_zooms_in():
    fh = [_fh(0, 0.0, 1.0, 1.2), _fh(1, 0.0, 0.6, 1.2), _fh(2, 0.0, 1.0, 0.8), _fh(3, 0.0, 0.6, 0.8),
          _fh(0, 0.5, 1.1, 1.2), _fh(1, 0.5, 0.7, 1.2), _fh(0, 1.0, 1.2, 1.2)]
    kerb = terrain_from_dict(KERB)
    pts, prims = foothold_marks(fh, kerb)
    assert not [p for p in prims if p.kind == "text"]  # no zoom given: no labels
    counts = []
    for zoom in (50.0, 150.0, 400.0, 2000.0):
        pts, prims = foothold_marks(fh, kerb, px_per_m=zoom)
        labels = [p for p in prims if p.kind == "text"]
        counts.append(len(labels))
        anchors = np.array([pts[p.idx[0]][:2] for p in labels])
        if len(anchors) > 1:
            d = np.linalg.norm(anchors[:, None] - anchors[None], axis=2) + np.eye(len(anchors)) * 1e9
            assert d.min() * zoom >= LABEL_SPACING_PX - 1e-6  # never two on top of each other
        for p in labels:
            n = p.key[2]
            assert p.text == time_label(fh[n].t_down) and p.layer == GROUND
            # outward from the body: a left leg's label to the left (+y), a front leg's ahead (+x)
            dx, dy = pts[p.idx[0]][:2] - np.array(fh[n].position[:2])
            assert np.sign(dy) == (1 if LEGS[fh[n].leg][0] == "L" else -1)
            assert np.sign(dx) == (1 if LEGS[fh[n].leg][1] == "F" else -1)
    assert counts == sorted(counts) and counts[0] < counts[-1] == len(fh)
    assert [time_label(t) for t in (0.0, 0.25, 1.5, 2.0)] == ["0", "0.25", "1.5", "2"]


def test_the_gif_draws_the_footholds(kerb, tmp_path):
    assert "footholds" in OVERLAYS
    assert parse_overlays("footholds,com", False) == ("com", "footholds")
    assert "footholds" in parse_overlays("all", False)
    replay = Replay(solved_terrain_result(), ("footholds",), size=(320, 240))
    pts, prims = replay.scene_at(0.5)
    marks = [p for p in prims if p.key[:2] == ("overlay", "foothold")]
    assert len(marks) == len(plan_footholds(kerb)[0])
    assert replay.frame(0.5).size == (320, 240)


def test_a_time_label_over_a_gaps_hole_is_white():
    gap = terrain_from_dict(GAP)  # x from 2.3 to 2.5
    fh = [_fh(0, 1.0, 2.295, 1.0), _fh(1, 1.0, 1.5, 1.0)]  # LF's label goes ahead (+x), over the hole
    pts, prims = foothold_marks(fh, gap, px_per_m=800.0)
    fills = {p.key[2]: p.style["fill"] for p in prims if p.kind == "text"}
    assert fills == {0: "#ffffff", 1: scene3d.FOOTHOLD_LABEL}
