"""The keys of every file format, in one nested description: scenario, result and study files.

Each format is a tree of plain dicts: a dict node lists the keys an object may hold (any
other key is refused, with the nearest known one: ``final.positon: unknown key (did you
mean final.position?)``); ``VALUE`` is a leaf whose value the format's reader checks;
``FREE`` is free content (the ``notes`` object: anything inside); ``MapOf(node)`` is an
object whose key names are data (the constraint groups of ``violations``, the dotted keys
of a study's ``vary``), each value described by ``node``.

The trees are built from the tables that define the keys: the model's fields
(``model.fields.MODEL_FIELDS``), the solver settings (``solver_settings.SOLVER_SETTINGS``)
and the timing (``schedule.gait.Timing``).  A key added later (a terrain, robots) is one
``register`` call (or one row of those tables); a result file embeds the scenario tree, so
it learns the new key too.

``check_format`` reads a file's ``format``: a file of a newer version than this program
reads says so (``written by a newer quadruped-gui``) instead of failing on its new keys.
"""

from __future__ import annotations

import dataclasses

from ..errors import InputError, unknown_key_message
from ..model.fields import MODEL_FIELDS
from ..schedule.gait import Timing
from .solver_settings import SOLVER_SETTINGS

VALUE = "value"  # a leaf: the reader checks its value
FREE = "free"  # free content: anything inside (``notes``)


@dataclasses.dataclass(frozen=True)
class MapOf:
    """An object whose key names are data; each value is described by ``node``."""

    node: object = VALUE


FORMATS = {"scenario": "quadruped-gui/scenario@1", "result": "quadruped-gui/result@1",
           "study": "quadruped-gui/study@1"}
WHAT = {"scenario": "scenario file", "result": "result file", "study": "study file"}


def _model_tree() -> dict:
    """The scenario's ``model`` object from the rows' paths: a string is an object key,
    an integer an index into a list (the list itself is a leaf)."""
    tree: dict = {}
    for f in MODEL_FIELDS:
        node = tree
        for p, nxt in zip(f.path[:-1], f.path[1:]):
            if isinstance(nxt, int):
                node.setdefault(p, VALUE)
                break
            node = node.setdefault(p, {})
        else:
            node[f.path[-1]] = VALUE
    # A robot with legs (``model.robot_model``): its reference and overrides.  The keys
    # inside ``legs`` and ``boxes`` are checked by the robot's reader.
    tree.update({"robot": VALUE, "stand_height": VALUE, "legs": VALUE, "boxes": VALUE})
    return tree


def _pose() -> dict:
    return {"position": VALUE, "euler_zyx_deg": VALUE}


def _solver() -> dict:
    return {s.key: VALUE for s in SOLVER_SETTINGS}


#: A scenario file (``files/scenario.py``).  ``name``, ``description`` (strings) and
#: ``notes`` (an object of anything) are the user's free text.
SCENARIO: dict = {
    "format": VALUE, "name": VALUE, "description": VALUE, "notes": FREE,
    "model": _model_tree(),
    "timing": {f.name: VALUE for f in dataclasses.fields(Timing)},
    "initial": _pose(), "final": _pose(),
    "gait": VALUE, "presets": VALUE,
    "solver": _solver(),
    "terrain": VALUE,  # checked, key by key, by terrain.format.terrain_from_dict
}

#: A result file (``files/results.py``): the scenario as solved, the resolved robot, the
#: plan's arrays and how the solve went.
RESULT: dict = {
    "format": VALUE, "name": VALUE, "description": VALUE, "notes": FREE,
    "status": VALUE, "ipopt_status": VALUE, "ipopt_message": VALUE, "message": VALUE,
    "iterations": VALUE, "solve_seconds": VALUE, "objective": VALUE,
    "ipopt_binding": VALUE, "ipopt_fallback": VALUE,  # which IPOPT binding solved it, and why not ctypes
    "warm_start": VALUE,  # whether the window's solve started from the previous plan
    "scenario": SCENARIO,
    "model": {k: VALUE for k in ("mass", "gravity", "inertia", "friction", "force_limit", "nominal_feet",
                                 "foot_lower", "foot_upper", "swing_height", "swing_clearance",
                                 "max_stance_slope_deg",
                                 # a robot with legs (model.robot_model.resolved_robot_block)
                                 "robot", "robot_id", "robot_name", "stand_height", "legs")},
    "initial": _pose(), "final": _pose(),
    "dt": VALUE, "quaternion_step": VALUE, "transcription": VALUE,
    "t": VALUE, "x": VALUE, "u": VALUE, "contact": VALUE, "mid": VALUE,
    "violations": MapOf(VALUE),
    "problem": {k: VALUE for k in ("variables", "constraints", "jacobian_nonzeros", "hessian_nonzeros")},
    "multipliers": {"constraints": MapOf(VALUE), "lower": VALUE, "upper": VALUE},
    "failure": {k: VALUE for k in ("group", "t", "knot", "leg", "value", "unit", "hint")},
    "options": {k: VALUE for k in ("hessian", "max_iter", "objective", "transcription", "joint_limits")},
}

#: A study file (``studies/study.py``); an inline ``base`` is a scenario object.  The
#: keys of ``vary`` are dotted scenario keys, checked by ``study.check_key``.
STUDY: dict = {
    "format": VALUE, "name": VALUE, "description": VALUE, "notes": FREE,
    "base": SCENARIO, "vary": MapOf(VALUE), "solver": _solver(), "timeout": VALUE,
}

SCHEMAS = {"scenario": SCENARIO, "result": RESULT, "study": STUDY}


def register(kind: str, key: str, node=VALUE) -> None:
    """Add the dotted ``key`` (``"terrain"``, ``"terrain.friction"``) to the ``kind``
    format's tree, described by ``node`` (``VALUE``, ``FREE``, ``MapOf`` or a dict of keys)."""
    tree = SCHEMAS[kind]
    *parents, last = key.split(".")
    for p in parents:
        nxt = tree.get(p)
        if not isinstance(nxt, dict):
            raise ValueError(f"{kind}: {p} in {key} is not an object of the format")
        tree = nxt
    tree[last] = node


def check_keys(d, node, path: str = "") -> None:
    """``InputError`` naming the first key of ``d`` (in file order, depth first) that
    ``node`` does not describe.  Values of the wrong type (a list where an object is
    expected) are left to the format's reader, which names them."""
    if isinstance(node, MapOf):
        if isinstance(d, dict):
            for k, v in d.items():
                check_keys(v, node.node, f"{path}{k}.")
        return
    if not isinstance(node, dict) or not isinstance(d, dict):
        return
    for k, v in d.items():
        if not isinstance(k, str) or k not in node:
            raise InputError(unknown_key_message(path, str(k), node))
        check_keys(v, node[k], f"{path}{k}.")


def dotted_keys(node, path: str = "", skip=("format", "notes")) -> list[str]:
    """Every dotted key of a tree (objects and leaves, not below ``FREE`` or ``MapOf``),
    in the tree's order; top-level keys in ``skip`` are left out."""
    out = []
    if not isinstance(node, dict):
        return out
    for k, sub in node.items():
        if not path and k in skip:
            continue
        out.append(path + k)
        out += dotted_keys(sub, f"{path}{k}.", skip)
    return out


def _version(fmt: str, kind_format: str) -> int | None:
    stem, _, version = kind_format.rpartition("@")
    if isinstance(fmt, str) and fmt.startswith(stem + "@") and fmt[len(stem) + 1:].isdigit():
        return int(fmt[len(stem) + 1:])
    return None


def check_format(d: dict, kind: str) -> None:
    """``InputError`` unless ``d["format"]`` is the ``kind`` format this program reads;
    a newer version of it, or another of our formats, is named as such."""
    expected = FORMATS[kind]
    fmt = d.get("format")
    if fmt == expected:
        return
    ours = _version(fmt, expected)
    if ours is not None and ours > _version(expected, expected):
        raise InputError(f"format: {fmt} was written by a newer quadruped-gui (this one reads {expected}); "
                         "update quadruped-gui to open it")
    for other, other_format in FORMATS.items():
        if other != kind and _version(fmt, other_format) is not None:
            raise InputError(f"format: expected {expected!r}, got {fmt!r} (a {WHAT[other]}, "
                             f"not a {WHAT[kind]})")
    raise InputError(f"format: expected {expected!r}, got {fmt!r}")


def check_file(d: dict, kind: str) -> None:
    """The format and every key of a parsed ``kind`` file (``InputError`` at the first problem)."""
    check_format(d, kind)
    check_keys(d, SCHEMAS[kind])


def check_free_text(d: dict, path: str = "") -> None:
    """``description`` must be a string and ``notes`` an object (of anything)."""
    if "description" in d and not isinstance(d["description"], str):
        raise InputError(f"{path}description: expected a string, got {d['description']!r}")
    if "notes" in d and not isinstance(d["notes"], dict):
        raise InputError(f"{path}notes: expected an object (of any keys), got {type(d['notes']).__name__}")
