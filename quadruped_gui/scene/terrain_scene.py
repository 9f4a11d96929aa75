"""The terrain's features as 3D-scene primitives (scene3d): each feature's strips between
its edges across (a box's top, each stair's tread, a ramp's slope) as filled faces at the
terrain height, the risers between them and the faces along its sides as vertical faces,
a gap as a dark hole on the ground. All in the ground layer: painted first, under the robot (which stands on them)."""

from __future__ import annotations

import numpy as np

from ..terrain import Gap, Terrain
from .scene3d import GROUND, Primitive, SceneBuilder

FEATURE_FILL = "#cfd8c4"
FEATURE_EDGE = "#7d8a70"
RISER_FILL = "#b3bea6"
GAP_FILL = "#3a3a3a"
_INSET = 1e-3  # m: corners taken this far inside a strip (off the blended edge)


def _world(f, u, v):
    c, s = f._axes()
    ox, oy = f.origin
    return ox + c * u - s * v, oy + s * u + c * v


def terrain_scene(terrain: Terrain, start: int = 0) -> tuple[np.ndarray, list[Primitive]]:
    """Points and primitives of ``terrain``'s features; point indices start at ``start``."""
    sb = SceneBuilder()
    prims: list[Primitive] = []
    for n, f in enumerate(terrain.features):
        hw = f.half_width
        if isinstance(f, Gap):
            lo, hi = f.u_extent
            corners = [(lo, -hw), (hi, -hw), (hi, hw), (lo, hw)]
            xy = [_world(f, u, v) for u, v in corners]
            idx = sb.add_points([[x, y, 0.0] for x, y in xy])
            prims.append(Primitive(("feature", n, "hole"), "polygon", tuple(i + start for i in idx), GROUND,
                                   {"fill": GAP_FILL, "outline": GAP_FILL}))
            continue
        cuts = sorted(set(f.u_edges) | set(f.u_extent))
        for j, (ua, ub) in enumerate(zip(cuts[:-1], cuts[1:])):
            corners = [(ua + _INSET, -hw + _INSET), (ub - _INSET, -hw + _INSET),
                       (ub - _INSET, hw - _INSET), (ua + _INSET, hw - _INSET)]
            xy = np.array([_world(f, u, v) for u, v in corners])
            m = 0.5 * terrain.edge_smoothing + _INSET  # the height off the blend
            probe = np.array([_world(f, min(max(u, ua + m), ub - m), min(max(v, -hw + m), hw - m))
                              for u, v in corners])
            z = terrain.height(probe[:, 0], probe[:, 1])
            idx = sb.add_points(np.column_stack([xy, z]))
            prims.append(Primitive(("feature", n, "top", j), "polygon", tuple(i + start for i in idx), GROUND,
                                   {"fill": FEATURE_FILL, "outline": FEATURE_EDGE}))
            for side, (a, b) in (("side-", (0, 1)), ("side+", (3, 2))):  # the faces along the sides
                sign = 1.0 if side == "side+" else -1.0
                out = np.array([_world(f, min(max(u, ua + m), ub - m), sign * (hw + m))
                                for u in (corners[a][0], corners[b][0])])
                zo = terrain.height(out[:, 0], out[:, 1])
                zi = z[[a, b]]
                if np.all(np.abs(zi - zo) < 1e-3):
                    continue
                edge = xy[[a, b]]
                quad = [[*edge[0], zi[0]], [*edge[1], zi[1]], [*edge[1], zo[1]], [*edge[0], zo[0]]]
                idx = sb.add_points(quad)
                prims.append(Primitive(("feature", n, side, j), "polygon", tuple(i + start for i in idx), GROUND,
                                       {"fill": RISER_FILL, "outline": FEATURE_EDGE}))
        for j, u in enumerate(cuts):  # the risers: where the height jumps across an edge
            m = 0.5 * terrain.edge_smoothing + 2 * _INSET
            a = np.array([_world(f, u - m, v) for v in (-hw + m, hw - m)])
            b = np.array([_world(f, u + m, v) for v in (-hw + m, hw - m)])
            za, zb = terrain.height(a[:, 0], a[:, 1]), terrain.height(b[:, 0], b[:, 1])
            if np.all(np.abs(za - zb) < 1e-3):
                continue
            mid = 0.5 * (a + b)
            quad = [[*mid[0], za[0]], [*mid[1], za[1]], [*mid[1], zb[1]], [*mid[0], zb[0]]]
            idx = sb.add_points(quad)
            prims.append(Primitive(("feature", n, "riser", j), "polygon", tuple(i + start for i in idx), GROUND,
                                   {"fill": RISER_FILL, "outline": FEATURE_EDGE}))
    return sb.array(), prims
