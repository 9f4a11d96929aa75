"""The ground the robot stands on (numpy only): one interface (``height_map.HeightMap``: the
height, its gradient and Hessian, the normal and tangents derived from them), the features
(``features``: box, stairs, ramp, gap), their sum (``terrain.Terrain``) and the scenario key
``terrain`` read and written (``format``). The rule is in docs/formats.md, "Terrain"."""

from .features import KINDS, Box, Feature, Field, Gap, Ramp, Stairs  # noqa: F401
from .format import terrain_from_dict, terrain_to_dict  # noqa: F401
from .height_map import HeightMap  # noqa: F401
from .terrain import DEFAULT_EDGE_SMOOTHING, FLAT, Terrain  # noqa: F401
