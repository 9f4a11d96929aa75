"""Overlay sizes follow the view's zoom (display-free): arrows, pyramids and line widths
read alike at any fitted zoom."""

import numpy as np
import pytest

from quadruped_gui.scene.scene3d import (ARROW_BW_PX, PYRAMID_PX, OverlayState, overlay_scene, overlay_sizes,
                                         fitted_view)
from quadruped_gui.srbd import Model


def state(model):
    feet = model.stance((1.0, 1.0, 0.42), (1.0, 0.0, 0.0, 0.0))
    forces = np.tile([0.0, 0.0, model.weight / 4], (4, 1))
    return OverlayState((1.0, 1.0, 0.42), np.asarray(feet), forces, (True,) * 4)


@pytest.mark.parametrize("ranges", [(2.0, 2.0, 1.0), (10.0, 5.0, 5.0)])
def test_a_body_weight_arrow_and_a_pyramid_have_the_same_screen_size_at_any_fitted_zoom(ranges):
    model = Model()
    view = fitted_view(ranges, 800, 500)
    s = overlay_sizes(view.zoom, model.weight)
    assert s.force_scale * model.weight * view.zoom == pytest.approx(ARROW_BW_PX)
    assert s.pyramid_height * view.zoom == pytest.approx(PYRAMID_PX)


def test_zooming_in_makes_the_overlays_shorter_in_metres_and_their_lines_wider():
    model = Model()
    far, near = overlay_sizes(100.0, model.weight), overlay_sizes(400.0, model.weight)
    assert near.force_scale < far.force_scale and near.pyramid_height < far.pyramid_height
    assert near.width_scale > far.width_scale
    st = state(model)
    for sizes in (far, near):
        pts, prims = overlay_scene(model, st, ("forces", "pyramids"), 0.8, sizes.force_scale,
                                   pyramid_height=sizes.pyramid_height, width_scale=sizes.width_scale)
        arrow = next(p for p in prims if p.key[:2] == ("overlay", "force"))
        length = np.linalg.norm(pts[arrow.idx[1]] - pts[arrow.idx[0]])
        assert length == pytest.approx(sizes.force_scale * model.weight / 4)
        assert arrow.style["width"] == max(1, round(3 * sizes.width_scale))
        pyr = [i for p in prims if p.key[1] != "force" for i in p.idx]
        feet_z = min(pts[i][2] for i in pyr)
        assert max(pts[i][2] for i in pyr) - feet_z == pytest.approx(sizes.pyramid_height)


def test_sizes_stay_sensible_at_extreme_zooms():
    w = Model().weight
    assert overlay_sizes(1.0, w).pyramid_height == 0.6 and overlay_sizes(1e5, w).pyramid_height == 0.03
    assert overlay_sizes(1.0, w).width_scale == 0.75 and overlay_sizes(1e5, w).width_scale == 2.0
