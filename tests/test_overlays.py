import numpy as np
import pytest

from quadruped_gui.scene import scene3d
from quadruped_gui.scene.scene3d import (GHOST_COLOUR, GROUND, LEG_COLOURS, OVERLAYS, OverlayState, RobotPose, com_projection, convex_hull_2d, force_arrows, friction_pyramids, ghost_plan, overlay_scene, robot_scene, support_polygon, swing_paths, swing_phases)
from quadruped_gui.srbd import Model

FEET = np.array([[1.34, 1.19, 0.0], [0.66, 1.19, 0.0], [1.34, 0.81, 0.0], [0.66, 0.81, 0.1]])


def ends(pts, pr):
    return pts[pr.idx[0]], pts[pr.idx[-1]]


def test_force_arrows_start_at_the_feet_with_length_proportional_to_force():
    f = np.array([[10.0, 0, 100.0], [0, 0, 0], [0, -20.0, 50.0], [0, 0, 200.0]])
    pts, prims = force_arrows(FEET, f, scale=0.002, start=5)
    assert [p.key for p in prims] == [("overlay", "force", i) for i in (0, 2, 3)]
    for pr, i in zip(prims, (0, 2, 3)):
        a, b = ends(pts, scene3d.replace(pr, idx=tuple(j - 5 for j in pr.idx)))
        np.testing.assert_allclose(a, FEET[i])
        np.testing.assert_allclose(b - a, 0.002 * f[i])
        assert pr.style["arrow"] == "last" and pr.style["fill"] == scene3d.FORCE_COLOUR
    assert min(min(p.idx) for p in prims) == 5
    assert "body weight" in scene3d.force_scale_text(0.002, 300.0)


def test_friction_pyramids_only_at_feet_in_contact_with_slope_mu():
    pts, prims = friction_pyramids(FEET, (True, False, True, False), mu=0.6, height=0.2)
    legs = {p.key[2] for p in prims}
    assert legs == {0, 2} and len(prims) == 16
    for pr in prims:
        if pr.key[3] < 4:  # apex → corner
            a, b = ends(pts, pr)
            d = b - a
            assert d[2] == pytest.approx(0.2)
            assert abs(d[0]) == pytest.approx(0.6 * 0.2) and abs(d[1]) == pytest.approx(0.6 * 0.2)


@pytest.mark.parametrize("contact, kind, n", [
    ((True, True, True, True), "polygon", 4),
    ((True, True, True, False), "polygon", 3),
    ((True, False, False, True), "line", 2),
    ((False, True, False, False), "mark", 1),
])
def test_support_polygon_is_the_hull_of_the_feet_in_contact_on_the_ground(contact, kind, n):
    pts, prims = support_polygon(FEET, contact)
    (pr,) = prims
    assert pr.kind == kind and len(pr.idx) == n and pr.layer == GROUND
    assert np.all(pts[:, 2] == 0.0)
    assert support_polygon(FEET, (False,) * 4)[1] == []


def test_hull_drops_an_inner_foot():
    pts = np.array([[0, 0], [2, 0], [1, 0.2], [1, 2]], float)
    assert sorted(convex_hull_2d(pts)) == [0, 1, 3]


def test_com_projection_marks_the_ground_under_the_com():
    pts, prims = com_projection((1.5, 2.0, 0.42))
    mark = next(p for p in prims if p.kind == "mark")
    np.testing.assert_allclose(pts[mark.idx[0]], (1.5, 2.0, 0.0))
    drop = next(p for p in prims if p.kind == "line")
    np.testing.assert_allclose(pts[list(drop.idx)], [(1.5, 2.0, 0.42), (1.5, 2.0, 0.0)])


def test_swing_phases_run_from_lift_off_to_touch_down():
    c = np.ones((8, 4), bool)
    c[2:5, 0] = False  # one swing of leg 0 from knot 2 to 4
    c[6:, 3] = False  # leg 3 ends in the air
    assert swing_phases(c) == [(0, 1, 5), (3, 5, 7)]
    x = np.zeros((8, 25))
    x[:, 13] = np.arange(8)  # LF foot x = knot index
    pts, prims = swing_paths(x, c)
    lf = next(p for p in prims if p.key[2] == 0)
    np.testing.assert_allclose(pts[list(lf.idx), 0], [1, 2, 3, 4, 5])
    assert lf.style["fill"] == LEG_COLOURS["LF"]


def test_ghost_plan_is_grey_and_keyed_apart_from_the_robot():
    model = Model()
    pose = RobotPose.standing(model, (1, 1, 0.42), (1, 0, 0, 0))
    _, robot = robot_scene(model, [pose], True, True)
    pts, ghost = ghost_plan(model, pose, path=np.array([[0, 0, 0.4], [1, 1, 0.4]]), start=100)
    assert not {p.key for p in robot} & {p.key for p in ghost}
    assert all(p.key[:2] == ("overlay", "ghost") for p in ghost)
    assert all(p.style["fill"] == GHOST_COLOUR for p in ghost if p.kind in ("line", "polyline"))
    assert min(min(p.idx) for p in ghost) >= 100 and max(max(p.idx) for p in ghost) < 100 + len(pts)


def _state():
    model = Model()
    x = np.zeros((6, 25))
    x[:, 13:25] = FEET.ravel()
    c = np.ones((6, 4), bool)
    c[2:4, 1] = False
    f = np.tile([0.0, 0.0, 75.0], (4, 1))
    return model, OverlayState(position=(1.0, 1.0, 0.42), feet=tuple(map(tuple, FEET)), forces=tuple(map(tuple, f)),
                               contact=(True, True, True, True), plan_x=x, plan_contact=c,
                               ghost=RobotPose.standing(model, (2, 1, 0.42), (1, 0, 0, 0)),
                               ghost_path=np.array([[1, 1, 0.42], [2, 1, 0.42]]),
                               footholds=(scene3d.Foothold(0, 0, 5, 0.0, 0.5, tuple(FEET[0])),))


KEY_OF = {"forces": "force", "pyramids": "pyramid", "support": "support", "com": "com", "swing": "swing",
          "footholds": "foothold", "ghost": "ghost"}


@pytest.mark.parametrize("name", OVERLAYS)
def test_each_overlay_flag_adds_and_removes_its_primitives(name):
    model, state = _state()
    others = [o for o in OVERLAYS if o != name]
    pts_on, on = overlay_scene(model, state, OVERLAYS, mu=0.8, start=10)
    pts_off, off = overlay_scene(model, state, others, mu=0.8, start=10)
    kinds_on = {p.key[1] for p in on}
    kinds_off = {p.key[1] for p in off}
    assert KEY_OF[name] in kinds_on and KEY_OF[name] not in kinds_off
    assert kinds_on - kinds_off == {KEY_OF[name]}
    for pts, prims in ((pts_on, on), (pts_off, off)):
        assert all(10 <= i < 10 + len(pts) for p in prims for i in p.idx)
        assert len({p.key for p in prims}) == len(prims)
    assert overlay_scene(model, state, (), mu=0.8) [1] == []
    with pytest.raises(ValueError):
        overlay_scene(model, state, ("nope",), mu=0.8)
