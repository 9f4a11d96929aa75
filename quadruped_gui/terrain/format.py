"""The scenario key ``terrain`` read and written (numpy only).

``terrain_from_dict(d, path="terrain")`` checks the object and raises ``InputError`` naming
the path at fault (``terrain.features[1].size: …``, ``terrain.features[0].kind: unknown kind
'volcano' (box, stairs, ramp, gap)``, ``terrain.features[0].heigth: unknown key (did you
mean terrain.features[0].height?)``); ``terrain_to_dict`` writes every key, defaults
included, so that reading it back gives an equal ``Terrain``. A scenario without the key
is flat ground (``terrain.FLAT``).
"""

from __future__ import annotations


from ..errors import InputError, refuse_unknown_keys
from .features import KINDS, REQUIRED
from .terrain import DEFAULT_EDGE_SMOOTHING, Terrain

TERRAIN_KEYS = ("edge_smoothing", "features")


def check_keys(d: dict, known, path: str) -> None:
    """``InputError`` for the first key of ``d`` not in ``known`` (``path``: the object's path)."""
    refuse_unknown_keys(d, known, f"{path}.")


def _object(value, path: str) -> dict:
    if not isinstance(value, dict):
        raise InputError(f"{path}: expected an object, got {value!r}")
    return value


def feature_from_dict(d, path: str):
    """One feature object (``{"kind": "box", …}``) as a feature; errors name ``path``."""
    d = _object(d, path)
    kinds = ", ".join(KINDS)
    if "kind" not in d:
        raise InputError(f"{path}.kind: missing ({kinds})")
    kind = d["kind"]
    cls = KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise InputError(f"{path}.kind: unknown kind {kind!r} ({kinds})")
    check_keys(d, ["kind"] + [f.key for f in cls.FIELDS], path)
    values = {}
    for f in cls.FIELDS:
        if f.key in d:
            values[f.key] = d[f.key]
        elif f.default is REQUIRED:
            raise InputError(f"{path}.{f.key}: missing ({kind} needs {', '.join(g.key for g in cls.FIELDS if g.default is REQUIRED)})")
    try:
        return cls(**values)
    except InputError as e:
        raise InputError(f"{path}.{e}") from None


def terrain_from_dict(d, path: str = "terrain") -> Terrain:
    """The scenario's ``terrain`` object as a ``Terrain``; ``InputError`` naming the path."""
    d = _object(d, path)
    check_keys(d, TERRAIN_KEYS, path)
    features = d.get("features", [])
    if not isinstance(features, list):
        raise InputError(f"{path}.features: expected a list of features, got {features!r}")
    feats = tuple(feature_from_dict(f, f"{path}.features[{i}]") for i, f in enumerate(features))
    try:
        return Terrain(d.get("edge_smoothing", DEFAULT_EDGE_SMOOTHING), feats)
    except InputError as e:
        raise InputError(f"{path}.{e}") from None


def terrain_to_dict(terrain: Terrain) -> dict:
    """The ``terrain`` object of a scenario file, every key written."""
    return {"edge_smoothing": terrain.edge_smoothing, "features": [f.to_dict() for f in terrain.features]}
