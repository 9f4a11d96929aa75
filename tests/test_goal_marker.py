"""Screen → ground plane, the inverse of the 3D view's projection (display-free)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("tkinter")

from quadruped_gui.gui.goal_marker import ground_point, marker_points  # noqa: E402
from quadruped_gui.scene.scene3d import View, project  # noqa: E402


@pytest.mark.parametrize("view", [View(), View(azimuth=70.0, elevation=55.0, zoom=140.0, pan=(30.0, -12.0)),
                                  View(elevation=90.0), View(azimuth=-150.0, elevation=8.0, distance=12.0)])
@pytest.mark.parametrize("z", [0.0, 0.42])
def test_ground_point_inverts_the_projection_on_the_plane(view, z):
    m = view.matrix(800, 500)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 5, 20), rng.uniform(0, 5, 20), np.full(20, z)])
    uv, _ = project(m, pts)
    for p, (u, v) in zip(pts, uv):
        q = ground_point(m, u, v, z)
        assert q is not None and np.allclose(q, p, atol=1e-9)


def test_ground_point_is_none_edge_on_and_behind_the_eye():
    edge = View(elevation=0.0, target=(2.5, 2.5, 0.0))
    m = edge.matrix(800, 500)
    u, v = project(m, np.array([[2.5, 2.5, 0.0]]))[0][0]
    assert ground_point(m, u, v, 0.0) is None  # the line of sight lies in the plane
    low = View(elevation=10.0)
    m = low.matrix(800, 500)
    # A pixel far above the horizon: the ray meets z = 0 only behind the eye.
    assert ground_point(m, 400.0, -5000.0, 0.0) is None


def test_marker_points_lie_under_the_goal():
    pts = marker_points((2.0, 1.5, 0.4), radius=0.1)
    assert np.allclose(np.hypot(pts["ring"][:, 0] - 2.0, pts["ring"][:, 1] - 1.5), 0.1)
    assert np.allclose(pts["ring"][:, 2], 0.0) and np.allclose(pts["ring"][0], pts["ring"][-1])
    assert np.allclose(pts["stem"], [[2.0, 1.5, 0.0], [2.0, 1.5, 0.4]])
