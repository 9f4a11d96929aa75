"""The checker's own terrain (quadruped_gui/verify/terrain_height.py, written from
docs/formats.md) against the terrain model: within 1 mm farther than edge_smoothing/2 from
every edge, within a few mm inside the bands (both follow the same rule), on random points
over the example terrains, the issue's block and turned features."""

import json

import numpy as np
import pytest

from terrains import EXAMPLES, TURNED, points_near_edges
from quadruped_gui.terrain import terrain_from_dict
from quadruped_gui.verify import terrain_height

CASES = {**EXAMPLES, "turned": TURNED, "turned_sharp": {**TURNED, "edge_smoothing": 0.0},
         "wide_blend": {**EXAMPLES["stairs"], "edge_smoothing": 0.5}}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_checker_and_the_model_agree_on_the_surface(name):
    d = json.loads(json.dumps(CASES[name]))                     # as read back from a result file
    model = terrain_from_dict(d)
    x, y = points_near_edges(model, 4000, np.random.default_rng(11))
    far = model.edge_distance(x, y) > model.edge_smoothing / 2
    assert far.sum() > 500 and (model.edge_smoothing == 0 or (~far).sum() > 500)
    h, grad = terrain_height.height_and_gradient(d, x, y)
    mh, mgrad = model.evaluate(x, y, order=1)[:2]
    assert np.abs(h - mh)[far].max() < 1e-3
    assert np.abs(h - mh)[~far].max(initial=0.0) < 3e-3
    assert np.abs(h - mh).max() < 1e-9                          # the same rule: equal to rounding
    assert np.abs(grad - mgrad).max() < 1e-9 * (1 + np.abs(mgrad).max())
    assert np.abs(terrain_height.normal(d, x, y) - model.normal(x, y)).max() < 1e-6
    assert np.abs(terrain_height.slope_deg(d, x, y) - model.slope_deg(x, y)).max() < 1e-6
    assert np.array_equal(terrain_height.in_gap(d, x, y), model.in_gap(x, y))
    assert np.allclose(terrain_height.edge_distance(d, x, y), model.edge_distance(x, y), rtol=0, atol=1e-12)


def test_the_checker_reads_the_defaults_and_flat_ground():
    x = np.array([0.0, 2.0])
    assert terrain_height.height(None, x, x).tolist() == [0.0, 0.0]
    assert terrain_height.normal({}, x, x).tolist() == [[0.0, 0.0, 1.0]] * 2
    gap = {"features": [{"kind": "gap", "start": [0, 0], "width": 1, "length": 0.4}]}   # depth 1 m, e 0.02 m
    assert terrain_height.height(gap, np.array([0.2, 0.4]), np.zeros(2)) == pytest.approx([-1.0, -0.5])
    assert terrain_height.in_gap(gap, np.array([0.2, 0.5]), np.zeros(2)).tolist() == [True, False]


def test_the_checker_gives_each_tread_its_height():
    stairs = {"edge_smoothing": 0.02, "features": [
        {"kind": "stairs", "start": [0, 0], "direction_deg": 90, "width": 1, "run": 0.3, "rise": 0.05, "count": 3}]}
    y = np.array([-0.1, 0.15, 0.45, 0.75, 1.0])
    assert terrain_height.height(stairs, np.zeros(5), y) == pytest.approx([0, 0.05, 0.10, 0.15, 0], abs=1e-15)


def test_a_terrain_two_millimetres_off_is_told_apart():
    d = json.loads(json.dumps(EXAMPLES["kerb"]))
    moved = json.loads(json.dumps(d))
    moved["features"][0]["height"] += 0.002
    model = terrain_from_dict(moved)
    x, y = points_near_edges(model, 1000, np.random.default_rng(2))
    far = model.edge_distance(x, y) > model.edge_smoothing / 2
    assert np.abs(terrain_height.height(d, x, y) - model.height(x, y))[far].max() > 1e-3
