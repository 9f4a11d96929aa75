"""Display-free tests of the view matrices, the projection and the scene."""

import math

import numpy as np
import pytest

from quadruped_gui.scene.scene3d import (BASE, GROUND, SPACE, Primitive, RobotPose, View, apply, box_corners, fitted_view, nice_step, paint_order, perspective, project, robot_scene, rotation_x, rotation_y, rotation_z, scaling, static_scene, translation, world_box)
from quadruped_gui.srbd import Model, euler_zyx_to_quat


@pytest.mark.parametrize("rot", [rotation_x, rotation_y, rotation_z])
def test_rotations_are_proper_and_right_handed(rot):
    m = rot(0.7)
    assert m.shape == (4, 4)
    r = m[:3, :3]
    assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
    assert np.allclose(m[3], [0, 0, 0, 1]) and np.allclose(m[:3, 3], 0)
    # Quarter turns: x→y about z, y→z about x, z→x about y.
    q = rot(math.pi / 2)
    e = np.eye(4)
    if rot is rotation_z:
        assert np.allclose(q @ e[0], e[1])
    if rot is rotation_x:
        assert np.allclose(q @ e[1], e[2])
    if rot is rotation_y:
        assert np.allclose(q @ e[2], e[0])


def test_translation_scaling_and_apply():
    pts = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    h = apply(translation(1, -1, 2) @ scaling(2, 3, 4), pts)
    assert np.allclose(h, [[3, 5, 14, 1], [1, -1, 2, 1]])


def test_perspective_divides_by_distance_from_eye():
    p = perspective(10.0)
    h = p @ np.array([2.0, 1.0, 0.0, 1.0])
    assert np.allclose(h[:2] / h[3], [0.2, 0.1])
    near = p @ np.array([2.0, 1.0, 5.0, 1.0])  # halfway to the eye: twice as large
    assert np.allclose(near[:2] / near[3], [0.4, 0.2]) and near[3] == pytest.approx(5.0)


def test_points_behind_the_eye_are_not_drawn():
    v = View(azimuth=0, elevation=0, zoom=1, target=(0, 0, 0), distance=5)
    uv, depth = project(v.matrix(100, 100), np.array([[10.0, 0, 0], [0, 0, 0]]))  # x toward the eye
    assert np.isnan(uv[0]).all() and depth[0] < 0
    assert np.allclose(uv[1], [50, 50]) and depth[1] == pytest.approx(5)


def test_start_axes_z_up_y_right_x_toward_viewer():
    v = View(azimuth=0.0, elevation=0.0, zoom=10.0, pan=(0, 0), target=(0, 0, 0), distance=50.0)
    m = v.matrix(200, 100)
    uv, depth = project(m, np.array([[0, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]]))
    o, y, z, x = uv
    assert np.allclose(o, [100, 50])
    assert y[0] > o[0] and y[1] == pytest.approx(o[1])          # y to the right
    assert z[1] < o[1] and z[0] == pytest.approx(o[0])          # z up (screen v down)
    assert np.allclose(x, o) and depth[3] < depth[0]            # x straight at the viewer
    assert np.allclose(BASE[:3, :3] @ [1, 0, 0], [0, 0, 1])


def test_zoom_is_pixels_per_metre_at_the_target():
    v = View(azimuth=0, elevation=0, zoom=37.0, target=(0, 0, 0), distance=20.0)
    uv, _ = project(v.matrix(0, 0), np.array([[0, 1.0, 0]]))
    assert uv[0, 0] == pytest.approx(37.0)


def test_rotate_pan_zoom_interactions():
    v = View()
    r = v.rotated(10, -5, "normal")
    assert r.azimuth == pytest.approx(v.azimuth + 4.0) and r.elevation == pytest.approx(v.elevation - 2.0)
    assert v.rotated(10, 0, "high").azimuth - v.azimuth == pytest.approx(2 * (r.azimuth - v.azimuth))
    assert v.rotated(0, 10000).elevation == 90.0  # clamped
    p = v.panned(12, -7)
    assert p.pan == (v.pan[0] + 12, v.pan[1] - 7)
    assert v.panned(12, 0, "low").pan[0] == v.pan[0] + 6
    z = v.zoomed(1)
    assert z.zoom > v.zoom and v.zoomed(-1).zoom < v.zoom


def test_wheel_zoom_keeps_the_point_under_the_pointer():
    v = fitted_view((5, 5, 5), 800, 600)
    size = (800, 600)
    p = np.array([[3.0, 1.0, 0.5]])
    uv0, _ = project(v.matrix(*size), p)
    z = v.zoomed(2, at=tuple(uv0[0]), size=size)
    uv1, _ = project(z.matrix(*size), p)
    assert np.allclose(uv0, uv1, atol=1e-6)
    assert z.zoom == pytest.approx(v.zoom * 1.12 ** 2)


def test_pan_moves_every_point_by_the_drag():
    v = View()
    pts = world_box((5, 5, 2))
    a, _ = project(v.matrix(640, 480), pts)
    b, _ = project(v.panned(15, -4).matrix(640, 480), pts)
    assert np.allclose(b - a, [15, -4])


def test_fitted_view_holds_the_world_box():
    for size in ((760, 640), (300, 900)):
        v = fitted_view((10, 5, 5), *size)
        uv, depth = project(v.matrix(*size), world_box((10, 5, 5)))
        assert (depth > 0).all()
        assert uv[:, 0].min() >= 0 and uv[:, 0].max() <= size[0]
        assert uv[:, 1].min() >= 0 and uv[:, 1].max() <= size[1]
        span = uv.max(axis=0) - uv.min(axis=0)
        assert max(span[0] / size[0], span[1] / size[1]) == pytest.approx(0.88, rel=0.05)


def test_eye_position_is_above_ground_for_positive_elevation():
    assert View(elevation=20).eye()[2] > 0
    assert View(elevation=-20).eye()[2] < 0
    v = View(azimuth=0, elevation=0, target=(1, 2, 0), distance=7)
    assert np.allclose(v.eye(), [8, 2, 0])  # x toward the viewer


def test_nice_step():
    assert nice_step(5) == 0.5 and nice_step(5, 5) == 1.0
    assert nice_step(100) == 10 and nice_step(100, 5) == 20
    assert nice_step(7, 5) == 2


def test_static_scene_axes_terrain_and_toggle():
    pts, prims = static_scene((5, 5, 5), True)
    kinds = {p.key[0] for p in prims}
    assert {"terrain", "grid", "axis", "axis-label", "tick"} <= kinds
    terrain = next(p for p in prims if p.key == ("terrain",))
    assert np.allclose(pts[list(terrain.idx)], [[0, 0, 0], [5, 0, 0], [5, 5, 0], [0, 5, 0]])
    assert (pts >= -0.1).all()  # first octant (labels a hair outside)
    assert static_scene((5, 5, 5), False)[1] == []


def test_robot_scene_box_legs_points_and_contacts():
    model = Model()
    q = euler_zyx_to_quat([30.0, 0.0, 0.0])
    robot = RobotPose.standing(model, (1.0, 1.0, 0.42), q)
    pts, prims = robot_scene(model, [robot], True, True)
    edges = [p for p in prims if p.key[2] == "edge"]
    legs = [p for p in prims if p.key[2] == "leg"]
    assert len(edges) == 12 and len(legs) == 4
    assert len([p for p in prims if p.kind == "point"]) == 13  # 8 vertices, 4 feet, the CoM
    com = [p for p in prims if p.key[2] == "com"]
    assert len(com) == 1 and np.allclose(pts[com[0].idx[0]], [1.0, 1.0, 0.42]) and com[0].label == "robot CoM"
    # The front marker leaves the front face's centre along the body x axis (yawed 30°).
    front = [p for p in prims if p.key[2] == "front"][0]
    a, b = pts[list(front.idx)]
    heading = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    assert np.allclose(a, np.array([1.0, 1.0, 0.42]) + model.body_size[0] / 2 * heading)
    assert np.allclose((b - a) / np.linalg.norm(b - a), heading)
    # Legs go from the hips (body underside) to the feet on the ground.
    for leg in legs:
        hip, foot = pts[list(leg.idx)]
        assert hip[2] == pytest.approx(0.42 - model.body_size[2] / 2) and foot[2] == pytest.approx(0.0)
    # Box corners are at the body size around the CoM.
    corners = pts[:8]
    assert np.allclose(corners.mean(axis=0), [1.0, 1.0, 0.42])
    assert np.linalg.norm(corners[0] - corners[7]) == pytest.approx(np.linalg.norm(model.body_size))
    c = RobotPose(robot.position, robot.quat, robot.feet, (True, False, True, False))
    _, prims = robot_scene(model, [c], True, False)
    marks = [p for p in prims if p.kind == "mark"]
    assert len(marks) == 2 and all(p.layer == GROUND for p in marks)
    assert [p.key[2] for p in prims if p.kind == "point"] == ["com"]  # the CoM shows without points
    assert robot_scene(model, [c], False, True)[1] == []


def test_box_corners_match_edges():
    c = box_corners((2, 4, 6))
    assert np.allclose(np.abs(c), [1, 2, 3])
    from quadruped_gui.scene.scene3d import BOX_EDGES
    for a, b in BOX_EDGES:
        assert np.count_nonzero(c[a] != c[b]) == 1  # an edge changes one coordinate


def test_paint_order_far_to_near_with_ground_first_from_above():
    prims = [Primitive(("near",), "line", (0, 1)), Primitive(("far",), "line", (2, 3)),
             Primitive(("ground",), "polygon", (4,), GROUND), Primitive(("pt",), "point", (0,)),
             Primitive(("gline",), "line", (4, 4), GROUND)]
    depth = np.array([1.0, 1.0, 9.0, 9.0, 5.0])
    order = [prims[i].key[0] for i in paint_order(prims, depth, True)]
    assert order == ["ground", "gline", "far", "near", "pt"]
    order = [prims[i].key[0] for i in paint_order(prims, depth, False)]
    assert order[:3] == ["far", "near", "pt"] and order[3:] == ["ground", "gline"]


def test_paint_order_on_a_real_scene_draws_far_edges_first():
    model = Model()
    v = View(target=(1, 1, 0.4), distance=6, zoom=200)
    pts, prims = robot_scene(model, [RobotPose.standing(model, (1, 1, 0.42), (1, 0, 0, 0))], True, True)
    uv, depth = project(v.matrix(800, 600), pts)
    order = paint_order(prims, depth, True)
    d = [np.mean(depth[list(prims[i].idx)]) for i in order if prims[i].layer == SPACE]
    assert all(a >= b - 1e-5 for a, b in zip(d, d[1:]))
