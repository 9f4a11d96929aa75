"""The terrain model (quadruped_gui/terrain): hand-computed heights of each kind, the exact
sharp height outside the edge bands, the blend's flat joints, and the analytic gradient,
Hessian, normal and tangents against finite differences (also inside the bands, near box
corners and on turned features)."""

import math

import numpy as np
import pytest

from terrains import EXAMPLES, TURNED, points_near_edges
from quadruped_gui.terrain import Box, Gap, Ramp, Stairs, Terrain, terrain_from_dict
from quadruped_gui.terrain.height_map import ramp, step

TERRAINS = {**EXAMPLES, "turned": TURNED,
            "turned_sharp_corners": {**TURNED, "edge_smoothing": 0.004}}


def at(terrain, x, y):
    return terrain.height(np.array([float(x)]), np.array([float(y)]))[0]


# ---------------------------------------------------------------- hand-computed values

def test_a_stair_has_its_height_on_each_tread_and_none_beyond():
    t = Terrain(0.02, (Stairs(start=(1.0, 2.0), width=1.0, run=0.3, rise=0.05, count=3),))
    for u, h in ((-0.2, 0.0), (0.15, 0.05), (0.45, 0.10), (0.75, 0.15), (1.05, 0.0)):
        assert at(t, 1.0 + u, 2.0) == pytest.approx(h, abs=1e-15)
    assert at(t, 1.45, 2.6) == 0.0                                    # beside it
    up = Terrain(0.02, (Stairs(start=(0.0, 0.0), width=1.0, run=0.3, rise=-0.05, count=3, direction_deg=90),))
    assert at(up, 0.0, 0.45) == pytest.approx(-0.10, abs=1e-15)       # descending, along +y
    assert at(up, 0.7, 0.45) == 0.0 and at(up, 0.45, 0.0) == pytest.approx(-0.025)  # beside it; on the first riser


def test_a_ramp_is_half_its_rise_at_mid_length_with_the_slope_rise_over_length():
    t = Terrain(0.02, (Ramp(start=(0.0, 0.0), width=1.0, length=1.0, rise=0.2),))
    p = (np.array([0.5, 0.25]), np.array([0.0, 0.1]))
    assert t.height(*p) == pytest.approx([0.1, 0.05], abs=1e-15)
    assert t.gradient(*p) == pytest.approx(np.array([[0.2, 0.0], [0.2, 0.0]]), abs=1e-15)
    assert t.slope_deg(*p) == pytest.approx([math.degrees(math.atan(0.2))] * 2)
    assert t.normal(*p)[0] == pytest.approx(np.array([-0.2, 0.0, 1.0]) / math.sqrt(1.04))
    t1, t2 = t.tangents(*p)
    assert t1[0] == pytest.approx(np.array([1.0, 0.0, 0.2]) / math.sqrt(1.04))
    assert t2[0] == pytest.approx([0.0, 1.0, 0.0])
    assert at(t, 1.1, 0.0) == 0.0                                     # a ramp alone ends in a drop


def test_a_gap_drops_by_its_depth_one_metre_by_default_and_knows_its_points():
    gaps = Terrain(0.02, (Box(center=(0.0, 0.0), size=(1.0, 1.0), height=0.05),
                          Gap(start=(2.0, 0.0), width=1.0, length=0.2),
                          Gap(start=(3.0, 0.0), width=1.0, length=0.2, depth=0.3)))
    x, y = np.array([2.1, 3.1, 2.5, 0.0, 2.0]), np.array([0.0, 0.2, 0.0, 0.0, 0.5])
    assert gaps.height(x[:3], y[:3]) == pytest.approx([-1.0, -0.3, 0.0], abs=1e-15)
    assert gaps.gaps_at(x, y).tolist() == [1, 2, -1, -1, 1]           # edges count as inside
    assert gaps.in_gap(x, y).tolist() == [True, True, False, False, True]


def test_a_pit_is_a_box_with_a_negative_height_and_overlapping_boxes_add():
    pit = Terrain(0.02, (Box(center=(1.0, 1.0), size=(0.4, 0.4), height=-0.1),))
    assert at(pit, 1.0, 1.0) == pytest.approx(-0.1) and at(pit, 1.3, 1.0) == 0.0
    two = Terrain(0.02, (Box(center=(0.0, 0.0), size=(2.0, 2.0), height=0.05),
                         Box(center=(1.0, 0.0), size=(1.0, 1.0), height=0.08, yaw_deg=45)))
    assert [at(two, *p) for p in ((0.8, 0.0), (-0.5, 0.0), (1.45, 0.0), (3.0, 0.0))] == pytest.approx(
        [0.13, 0.05, 0.08, 0.0], abs=1e-15)


def test_a_turned_box_covers_its_turned_rectangle():
    box = Terrain(0.0, (Box(center=(0.0, 0.0), size=(2.0, 0.4), height=0.1, yaw_deg=90),))
    assert at(box, 0.0, 0.9) == 0.1 and at(box, 0.9, 0.0) == 0.0


def test_on_an_edge_the_blend_is_half_the_jump_with_the_quintic_slope():
    e = 0.02
    box = Terrain(e, (Box(center=(0.0, 0.0), size=(1.0, 1.0), height=0.1),))
    x, y = np.array([0.5]), np.array([0.0])
    assert box.height(x, y)[0] == pytest.approx(0.05)
    assert box.gradient(x, y)[0] == pytest.approx([-0.1 * 1.875 / e, 0.0])   # s'(½) = 15/8
    value, first, second = step(np.array([-e / 2, e / 2, 0.0]), e)
    assert value.tolist() == [0.0, 1.0, 0.5] and first[:2].tolist() == [0.0, 0.0]
    assert second.tolist() == [0.0, 0.0, 0.0]                                   # C²: no jump at the band's ends
    kink = ramp(np.array([-e / 2, e / 2, 0.7, -0.7]), e)[0]
    assert kink == pytest.approx([0.0, e / 2, 0.7, 0.0], abs=1e-18)


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_farther_than_half_the_smoothing_from_every_edge_the_height_is_exactly_the_sharp_one(name):
    t = terrain_from_dict(TERRAINS[name])
    sharp = Terrain(0.0, t.features)
    x, y = points_near_edges(t, 3000, np.random.default_rng(1))
    out = t.edge_distance(x, y) > t.edge_smoothing / 2
    assert out.sum() > 800
    assert np.abs(t.height(x[out], y[out]) - sharp.height(x[out], y[out])).max() < 1e-14
    inside = ~out & (t.edge_distance(x, y) < t.edge_smoothing / 4)
    assert np.abs(t.height(x[inside], y[inside]) - sharp.height(x[inside], y[inside])).max() > 1e-3


def test_stairs_followed_by_a_landing_of_their_height_are_exactly_flat_across_the_joint():
    t = terrain_from_dict(EXAMPLES["stairs"])
    x = np.linspace(2.0 + 1.05 - 0.17, 2.0 + 1.05 + 0.3, 401)          # the last tread, the joint, the landing
    y = np.full_like(x, 1.3)
    h, g, hess = t.evaluate(x, y)
    assert np.abs(h - 0.15).max() < 1e-15
    assert np.abs(g).max() < 1e-12 and np.abs(hess).max() < 1e-9


def test_a_ramp_into_a_plateau_of_its_rise_has_only_the_blended_kink():
    t = terrain_from_dict(EXAMPLES["ramp_plateau"])
    x = np.linspace(2.9, 3.2, 301)
    h, g, _ = t.evaluate(x, np.full_like(x, 1.0))
    assert np.all(np.diff(h) >= 0) and h.max() == pytest.approx(0.15, abs=1e-15)
    assert np.abs(g[:, 0]).max() <= 0.15 + 1e-12                      # no step edge, only the slope going to 0
    assert h[x >= 3.01] == pytest.approx(0.15, abs=1e-15)


def test_shapes_follow_the_points():
    t = terrain_from_dict(TURNED)
    x = np.zeros(5)
    assert [a.shape for a in t.evaluate(x, x)] == [(5,), (5, 2), (5, 2, 2)]
    assert t.normal(x, x).shape == (5, 3) and t.normal_jacobian(x, x)[1].shape == (5, 3, 2)
    assert t.height(0.3, -0.2).shape == () and t.gaps_at(x, x).shape == (5,)
    assert Terrain().height(x, x).tolist() == [0.0] * 5 and not Terrain().in_gap(x, x).any()


# ---------------------------------------------------------------- derivatives

H = 1e-6


def fd(f, x, y):
    """Central differences of f in x and y: f's shape + (2,)."""
    return np.stack([(f(x + H, y) - f(x - H, y)) / (2 * H), (f(x, y + H) - f(x, y - H)) / (2 * H)], axis=-1)


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_gradient_and_hessian_match_finite_differences(name):
    t = terrain_from_dict(TERRAINS[name])
    x, y = points_near_edges(t, 600, np.random.default_rng(7))
    _, g, hess = t.evaluate(x, y)
    scale_g = 1.0 + np.abs(g).max()
    scale_h = 1.0 + np.abs(hess).max()
    assert np.abs(g - fd(t.height, x, y)).max() < 1e-6 * scale_g
    assert np.abs(hess - fd(t.gradient, x, y)).max() < 1e-5 * scale_h
    assert np.allclose(hess, np.swapaxes(hess, -1, -2))
    assert np.abs(hess).max() > 1.0                                   # the sample reaches into the bands


@pytest.mark.parametrize("name", ["turned", "issue_block"])
def test_normal_and_tangent_jacobians_match_finite_differences(name):
    t = terrain_from_dict(TERRAINS[name])
    x, y = points_near_edges(t, 400, np.random.default_rng(3))
    n, dn = t.normal_jacobian(x, y)
    assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-14
    assert np.abs(dn - fd(lambda a, b: t.normal(a, b), x, y)).max() < 1e-5 * (1 + np.abs(dn).max())
    (t1, dt1), (t2, dt2) = t.tangents_jacobian(x, y)
    assert np.abs(np.einsum("ni,ni->n", n, t1)).max() < 1e-14 and np.abs(np.einsum("ni,ni->n", n, t2)).max() < 1e-14
    for k, dt in ((0, dt1), (1, dt2)):
        assert np.abs(dt - fd(lambda a, b: t.tangents(a, b)[k], x, y)).max() < 1e-5 * (1 + np.abs(dt).max())


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_third_derivatives_match_finite_differences_of_the_hessian(name):
    t = terrain_from_dict(TERRAINS[name])
    x, y = points_near_edges(t, 600, np.random.default_rng(11))
    third = t.third(x, y)
    scale = 1.0 + np.abs(third).max()
    assert np.abs(third - fd(t.hessian, x, y)).max() < 1e-4 * scale
    assert np.allclose(third, np.swapaxes(third, -1, -3)) and np.allclose(third, np.swapaxes(third, -1, -2))
    assert np.abs(third).max() > 10.0                                  # the sample reaches into the bands
