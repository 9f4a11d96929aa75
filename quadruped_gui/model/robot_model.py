"""A real robot as the planner's model: ``model.robot`` in a scenario, its overrides, its
kinematic boxes (numpy only).

A scenario's ``model`` object either describes the original's box robot (``seed``, the
fields of ``model.fields``) or names a robot with legs::

    "model": {"robot": "unitree_go2", "mass": 15.74, "inertia": {"xx": 0.18},
              "friction": 0.8, "boxes": {"LF": {"lower": [...], "upper": [...]}}}

``robot`` is a library id (``model.robot.library_ids``) or a robot file's path, relative to
the scenario file's folder (a name ending in ``.json``).  Any of the robot's own numbers may
be overridden: ``mass``, a single ``inertia`` entry, ``stand_height``, any key of ``legs``
(``legs.LF.joints.kfe.torque``); the seed's shape keys (``body_size``, ``feet``) are an
error with a robot.  The other model fields (``gravity``, ``friction``, ``force_limit_factor``,
``swing_height``, ``swing_clearance``, ``max_stance_slope_deg``) keep their meaning.

**The kinematic box rule** (``leg_box``, docs/robots.md "Kinematic boxes"): each foot's box is
centred on its nominal foot, with half-extents ``s·(0.40, 0.25, 0.25)·(thigh + shank)`` in
x, y, z, where ``s`` ∈ (0, 1] is the largest scale (bisection to 1 %) for which every point of a
5 × 5 × 5 grid over the box, taken as a contact point with the body at its nominal pose,
is reachable by the leg's inverse kinematics with every joint at least ``JOINT_MARGIN``
inside its range and the knee at least ``KNEE_MARGIN`` from straight; the box then stops
``MIDLINE_GAP`` short of the body's mid-plane y = 0 (so a left and a right foot's boxes never
overlap).  ``boxes`` in the scenario overrides it per leg.
"""

from __future__ import annotations

import copy
import dataclasses
import os
from pathlib import Path

import numpy as np

from ..errors import InputError, refuse_unknown_keys
from ..srbd import LEGS, Model
from . import kinematics
from .fields import MODEL_FIELDS
from .robot import INERTIA_KEYS, Robot, library_ids, library_robot, load_robot, robot_from_dict, robot_to_dict

#: The original's box robot (``srbd.Model``'s fields; a scenario without ``model.robot``).
SEED_ID = "seed"


def robot_ids() -> tuple:
    """Every robot a scenario can name by id: the seed, then the library's."""
    return (SEED_ID,) + tuple(library_ids())


#: Shape of the box before scaling, in leg lengths (thigh + shank): x, y, z half-extents.
BOX_SHAPE = (0.40, 0.25, 0.25)
JOINT_MARGIN = 0.05  # rad inside each joint's range
KNEE_MARGIN = 0.15  # rad from a straight knee
MIDLINE_GAP = 0.02  # m between a box and the body's mid-plane
GRID = 5
#: The model fields that describe the seed's box shape: not allowed beside ``robot``.
SEED_SHAPE_KEYS = ("body_size", "feet")
#: The model fields a robot keeps (their rows in ``model.fields``), besides its own numbers.
SHARED_FIELDS = tuple(f for f in MODEL_FIELDS if f.path[0] not in SEED_SHAPE_KEYS + ("mass", "inertia"))
ROBOT_OBJECT_KEYS = ("robot", "mass", "inertia", "stand_height", "legs", "boxes") + tuple(
    f.path[0] for f in SHARED_FIELDS)


def _feasible(leg, centres: np.ndarray) -> bool:
    """Every foot centre (…, 3) relative to the hip reachable inside the margins."""
    ik = kinematics.inverse_kinematics(leg, centres)
    if not np.all(ik.reachable):
        return False
    q = ik.q
    if np.any(q < leg.lower + JOINT_MARGIN) or np.any(q > leg.upper - JOINT_MARGIN):
        return False
    return bool(np.all(np.abs(q[..., 2]) >= KNEE_MARGIN))


def _grid(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    axes = [np.linspace(lo[j], hi[j], GRID) for j in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def leg_box(robot: Robot, leg_name: str, stand_height: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners (3,), (3,) of a leg's kinematic box, base frame relative to the
    CoM, m, by the rule in this module's docstring; ``InputError`` when even a small box
    around the nominal foot cannot be reached."""
    leg = robot.leg(leg_name)
    h = robot.stand_height if stand_height is None else stand_height
    nominal = np.array([leg.foot[0], leg.foot[1], -h])
    hip = np.array(leg.hip)
    radius = np.array([0.0, 0.0, leg.foot_radius])
    half0 = np.array(BOX_SHAPE) * (leg.thigh + leg.shank)

    def ok(s: float) -> bool:
        pts = _grid(nominal - s * half0, nominal + s * half0)
        return _feasible(leg, pts + radius - hip)

    if not ok(0.02):
        ik = kinematics.inverse_kinematics(leg, nominal + radius - hip)
        why = ("beyond its reach" if not ik.reachable else
               "with a joint at the end of its range or the knee straight")
        raise InputError(f"legs.{leg_name}: the nominal foot at the stand height {h:.3f} m is {why}, "
                         "so no kinematic box can be derived (set model.boxes."
                         f"{leg_name}, or another stand_height)")
    lo, hi = 0.02, 1.0
    if ok(hi):
        lo = hi
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    lower, upper = nominal - lo * half0, nominal + lo * half0
    side = 1.0 if nominal[1] > 0 else -1.0
    if side > 0:
        lower[1] = max(lower[1], MIDLINE_GAP)
    else:
        upper[1] = min(upper[1], -MIDLINE_GAP)
    return lower, upper


def robot_boxes(robot: Robot, stand_height: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (4, 3): every leg's box by ``leg_box``, in the order LF LH RF RH."""
    boxes = [leg_box(robot, g, stand_height) for g in LEGS]
    return np.array([b[0] for b in boxes]), np.array([b[1] for b in boxes])


def drawing_size(robot: Robot) -> tuple[float, float, float]:
    """The body box the window and the GIF draw for a robot: it spans its hips with a margin."""
    hips = np.array([g.hip for g in robot.legs])
    scale = max(g.thigh + g.shank for g in robot.legs)
    lx = 2.0 * np.abs(hips[:, 0]).max() + 0.15 * scale
    ly = 2.0 * np.abs(hips[:, 1]).max() + 0.05 * scale
    lz = max(0.25 * scale, 2.0 * np.abs(hips[:, 2]).max() + 0.05)
    return (float(lx), float(ly), float(lz))


# --------------------------------------------------------------------------------------
# The scenario's model object.

def resolve_robot(ref, base_dir=None, path: str = "model.robot") -> Robot:
    """The robot a scenario names: a library id, or a robot file relative to ``base_dir``."""
    if not isinstance(ref, str) or not ref:
        raise InputError(f"{path}: expected a library robot's id or a robot file's path, got {ref!r}")
    if ref.endswith(".json") or "/" in ref or "\\" in ref:
        p = Path(ref)
        if not p.is_absolute() and base_dir is not None:
            p = Path(base_dir) / p
        if not p.exists():
            raise InputError(f"{path}: no robot file {ref!r}"
                             + (f" (looked in {Path(base_dir)})" if base_dir is not None and not Path(ref).is_absolute() else ""))
        return load_robot(p)
    ids = [SEED_ID] + list(library_ids())
    if ref not in ids:
        import difflib
        near = difflib.get_close_matches(ref, ids, n=1)
        hint = f"did you mean {near[0]}? " if near else ""
        raise InputError(f"{path}: unknown robot {ref!r} ({hint}known: {', '.join(ids)}; or a robot "
                         f"file's path ending in .json)")
    if ref == SEED_ID:
        raise InputError(f"{path}: the seed is the original's box robot, not a robot with legs")
    return library_robot(ref)


def _merge(base: dict, over: dict, path: str) -> dict:
    """``base`` with ``over``'s keys put in, object by object; unknown keys name their path."""
    out = copy.deepcopy(base)
    refuse_unknown_keys(over, tuple(base), path)
    for k, v in over.items():
        if isinstance(base[k], dict):
            if not isinstance(v, dict):
                raise InputError(f"{path}{k}: expected an object, got {v!r}")
            out[k] = _merge(base[k], v, f"{path}{k}.")
        else:
            out[k] = copy.deepcopy(v)
    return out


def _box_overrides(d, path: str) -> dict:
    if not isinstance(d, dict):
        raise InputError(f"{path.rstrip('.')}: expected an object of legs, got {d!r}")
    refuse_unknown_keys(d, LEGS, path)
    out = {}
    for leg, b in d.items():
        p = f"{path}{leg}."
        if not isinstance(b, dict):
            raise InputError(f"{p.rstrip('.')}: expected an object with lower and upper, got {b!r}")
        refuse_unknown_keys(b, ("lower", "upper"), p)
        pair = []
        for k in ("lower", "upper"):
            if k not in b:
                raise InputError(f"{p}{k}: missing")
            v = b[k]
            if (not isinstance(v, (list, tuple)) or len(v) != 3
                    or any(isinstance(a, bool) or not isinstance(a, (int, float)) or not np.isfinite(a) for a in v)):
                raise InputError(f"{p}{k}: expected a list of 3 numbers, got {v!r}")
            pair.append(np.array(v, float))
        if np.any(pair[0] >= pair[1]):
            raise InputError(f"{p}upper: each entry must be above lower's, got {list(pair[1])} and {list(pair[0])}")
        out[leg] = pair
    return out


def robot_model(robot: Robot, *, boxes: dict | None = None, **fields) -> Model:
    """The planner's model of ``robot`` (its mass, inertia, nominal feet, boxes by the rule or
    ``boxes`` per leg) with the other model fields (``friction``, …) given by keyword."""
    lower, upper = robot_boxes(robot)
    for leg, (lo, hi) in (boxes or {}).items():
        i = LEGS.index(leg)
        lower[i], upper[i] = lo, hi
    feet = np.array([[g.foot[0], g.foot[1], -robot.stand_height] for g in (robot.leg(n) for n in LEGS)])
    size = drawing_size(robot)
    try:
        return Model(mass=robot.mass, inertia=robot.inertia_matrix, body_size=size,
                     leg_height=max(robot.stand_height - size[2] / 2.0, 1e-3),
                     feet=feet, boxes=(lower, upper), robot=robot, **fields)
    except InputError as e:
        msg = str(e)
        if msg.startswith("kinematic box of "):
            leg = msg[len("kinematic box of "):].split(":")[0]
            msg = f"model.boxes.{leg}:" + msg.split(":", 1)[1]
        raise InputError(msg) from None


def robot_model_from_dict(d: dict, base_dir=None) -> Model:
    """The model of a scenario's ``model`` object that names a ``robot``; errors name the key."""
    for k in SEED_SHAPE_KEYS:
        if k in d:
            raise InputError(f"model.{k}: the seed robot's shape; a robot with legs (model.robot "
                             f"{d['robot']!r}) takes its feet from its legs: remove model.{k}")
    refuse_unknown_keys(d, ROBOT_OBJECT_KEYS, "model.")
    robot = resolve_robot(d["robot"], base_dir)
    over = {k: d[k] for k in ("mass", "inertia", "stand_height", "legs") if k in d}
    if over:
        base = robot_to_dict(robot)
        if "inertia" in over and isinstance(over["inertia"], dict):
            refuse_unknown_keys(over["inertia"], INERTIA_KEYS, "model.inertia.")
        merged = _merge(base, over, "model.")
        robot = robot_from_dict(merged, "model.")
    robot = _with_ref(robot, d["robot"], base_dir)
    fields = {}
    for f in SHARED_FIELDS:
        if f.path[0] in d:
            fields[f.model_attr] = f.check(d[f.path[0]], f.file_key)
    boxes = _box_overrides(d["boxes"], "model.boxes.") if "boxes" in d else None
    return robot_model(robot, boxes=boxes, **fields)


def _with_ref(robot: Robot, ref: str, base_dir=None) -> Robot:
    """``robot`` remembering how the scenario named it (and the folder a path is relative to)."""
    return dataclasses.replace(robot, ref=ref, base_dir=None if base_dir is None else str(base_dir))


def robot_model_to_dict(model: Model) -> dict:
    """The scenario's ``model`` object of a robot model: the reference and what differs from
    the robot it names (``robot_model_from_dict`` of it gives the same model)."""
    robot = model.robot
    ref = robot.ref or robot.id
    try:
        named = resolve_robot(ref, robot.base_dir)
    except InputError:
        named = None
    out: dict = {"robot": ref}
    mine = robot_to_dict(robot)
    theirs = robot_to_dict(named) if named is not None else None
    if theirs is None:
        theirs = mine  # the file is gone: keep the reference, the numbers are in the result
    if mine["mass"] != theirs["mass"]:
        out["mass"] = mine["mass"]
    inertia = {k: v for k, v in mine["inertia"].items() if v != theirs["inertia"][k]}
    if inertia:
        out["inertia"] = inertia
    if mine["stand_height"] != theirs["stand_height"]:
        out["stand_height"] = mine["stand_height"]
    legs = _diff(mine["legs"], theirs["legs"])
    if legs:
        out["legs"] = legs
    base = Model()
    for f in SHARED_FIELDS:
        v = getattr(model, f.model_attr)
        if not f.omit_default or v != getattr(base, f.model_attr):
            out[f.path[0]] = v
    derived = robot_boxes(robot)
    boxes = {}
    for i, leg in enumerate(LEGS):
        lo, hi = model.foot_lower[i], model.foot_upper[i]
        if not (np.array_equal(lo, derived[0][i]) and np.array_equal(hi, derived[1][i])):
            boxes[leg] = {"lower": lo.tolist(), "upper": hi.tolist()}
    if boxes:
        out["boxes"] = boxes
    return out


def _diff(mine, theirs):
    if isinstance(mine, dict) and isinstance(theirs, dict):
        out = {}
        for k, v in mine.items():
            if k not in theirs:
                out[k] = v
                continue
            sub = _diff(v, theirs[k])
            if sub is not None and sub != {}:
                out[k] = sub
        return out
    return None if mine == theirs else mine


# --------------------------------------------------------------------------------------
# One entry for the scenario's model object, seed or robot.

#: Keys that only a model naming a ``robot`` may have.
ROBOT_ONLY_KEYS = ("stand_height", "legs", "boxes")


def model_from_object(d, base_dir=None) -> Model:
    """The model of a scenario's ``model`` object: the seed's fields (``model.fields``) or a
    ``robot`` with its overrides; robot file paths are relative to ``base_dir``."""
    from .fields import model_from_dict
    if isinstance(d, dict) and d.get("robot") == SEED_ID:  # the original's box, named
        return _seed_model(d)
    elif isinstance(d, dict) and "robot" in d:
        return robot_model_from_dict(d, base_dir)
    if isinstance(d, dict):
        for k in ROBOT_ONLY_KEYS:
            if k in d:
                raise InputError(f"model.{k}: only for a robot with legs (give model.robot, "
                                 f"e.g. \"unitree_go2\")")
    return model_from_dict(d)


def _seed_model(d: dict) -> Model:
    """``{"robot": "seed", …}``: the seed's fields; ``stand_height`` (as ``robots seed --json``
    prints it) stands for ``feet.leg_height + body_size[2] / 2``."""
    from .fields import model_from_dict
    d = {k: v for k, v in d.items() if k != "robot"}
    for k in ("legs", "boxes"):
        if k in d:
            raise InputError(f"model.{k}: only for a robot with legs; the seed has none")
    if "stand_height" not in d:
        return model_from_dict(d)
    sh = d.pop("stand_height")
    if isinstance(sh, bool) or not isinstance(sh, (int, float)):
        raise InputError(f"model.stand_height: expected a number (m), got {sh!r}")
    model = model_from_dict(d)
    leg_height = float(sh) - model.body_size[2] / 2.0
    given = d.get("feet", {}).get("leg_height") if isinstance(d.get("feet"), dict) else None
    if given is not None and abs(float(given) - leg_height) > 1e-9:
        raise InputError(f"model.stand_height: {sh} m disagrees with feet.leg_height {given} m "
                         f"(the seed's stand height is feet.leg_height + body_size[2] / 2); give one of them")
    feet = dict(d.get("feet", {}), leg_height=leg_height)
    return model_from_dict(dict(d, feet=feet))


def _is_path(ref: str) -> bool:
    return ref.endswith(".json") or "/" in ref or "\\" in ref


def model_to_object(model: Model, portable: bool = False, folder=None) -> dict:
    """The scenario's ``model`` object of ``model``.  A robot file named by a relative path
    is written, with ``portable``, as its absolute path (for a scenario sent to another
    process); with ``folder``, relative to that folder (a scenario saved elsewhere than it
    was opened from keeps naming the same file)."""
    from .fields import model_to_dict
    if model.robot is None:
        return model_to_dict(model)
    out = robot_model_to_dict(model)
    ref = out["robot"]
    base = model.robot.base_dir
    if base is not None and _is_path(ref) and not Path(ref).is_absolute():
        target = (Path(base) / ref).resolve()
        if portable:
            out["robot"] = str(target)
        elif folder is not None:
            out["robot"] = Path(os.path.relpath(target, Path(folder).resolve())).as_posix()
    return out


def resolved_robot_block(model: Model) -> dict:
    """What a result file's ``model`` block adds for a robot with legs: its reference, id,
    name, stand height and legs (the robot file's keys), so the result stands alone."""
    if model.robot is None:
        return {}
    r = robot_to_dict(model.robot)
    return {"robot": model.robot.ref or model.robot.id, "robot_id": r["id"], "robot_name": r["name"],
            "stand_height": model.stand_height, "legs": r["legs"]}


def model_from_resolved_block(m: dict) -> Model:
    """The model of a result's ``model`` block that holds a robot (``resolved_robot_block``)."""
    inertia = np.asarray(m["inertia"], float)
    robot = robot_from_dict({
        "id": m.get("robot_id", m["robot"]), "name": m.get("robot_name", ""), "mass": m["mass"],
        "inertia": {"xx": inertia[0, 0], "yy": inertia[1, 1], "zz": inertia[2, 2],
                    "xy": inertia[0, 1], "xz": inertia[0, 2], "yz": inertia[1, 2]},
        "stand_height": m["stand_height"], "legs": m["legs"]}, "model.")
    robot = dataclasses.replace(robot, ref=m["robot"])
    size = drawing_size(robot)
    mass, grav = float(m["mass"]), float(m["gravity"])
    return Model(mass=mass, gravity=grav, inertia=inertia, body_size=size,
                 leg_height=max(float(m["stand_height"]) - size[2] / 2.0, 1e-3),
                 friction=float(m["friction"]), force_limit_factor=float(m["force_limit"]) / (mass * grav),
                 swing_height=float(m.get("swing_height", 0.0)), swing_clearance=float(m.get("swing_clearance", 0.0)),
                 max_stance_slope_deg=float(m.get("max_stance_slope_deg", 30.0)),
                 feet=m["nominal_feet"], boxes=(m["foot_lower"], m["foot_upper"]), robot=robot)
