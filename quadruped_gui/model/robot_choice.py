"""Choosing a scenario's robot and editing its own numbers (numpy only; the window's Robot
tab and ``gui.document`` use it).

A model is either the original's box robot (``SEED``, the fields of ``model.fields``) or a
robot with legs (``model.robot``): a library robot (``robot.library_ids``) or a robot file
named by its path.  ``model_with_robot`` changes the robot and keeps the fields both kinds
share (``robot_model.SHARED_FIELDS``: gravity, friction, force limit, swing height, …);
``model_with_robot_value`` overrides one of a robot's own numbers (``ROBOT_FIELDS``: mass,
an inertia entry, stand height) the way a scenario's ``model`` object does; the kinematic
boxes follow the stand height by the rule of ``robot_model`` (``BOX_RULE``) unless the
scenario overrides them.  ``model_rebased`` names a robot file relative to another folder
(a scenario saved elsewhere).
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..srbd import LEGS, Model
from .fields import FIELDS_BY_KEY, ModelField
from .robot import INERTIA_KEYS, JOINTS, Robot
from .robot_model import (BOX_SHAPE, SHARED_FIELDS, _with_ref, resolve_robot,
                          robot_boxes, robot_model)

SEED = "seed"
#: A robot's own numbers the window edits: the seed's rows for the mass and the inertia, and
#: the stand height.
STAND_HEIGHT = ModelField("stand_height", ("stand_height",), "stand height", "m", positive=True)
ROBOT_FIELDS: tuple[ModelField, ...] = tuple(FIELDS_BY_KEY[k] for k in ("mass", "ixx", "iyy", "izz", "ixy", "ixz", "iyz")) \
    + (STAND_HEIGHT,)
_INERTIA_INDEX = {"ixx": 0, "iyy": 1, "izz": 2, "ixy": 3, "ixz": 4, "iyz": 5}
#: The kinematic box rule in one line (``robot_model.leg_box``, docs/robots.md).
BOX_RULE = (f"centred on the nominal foot, s·({BOX_SHAPE[0]:.2f}, {BOX_SHAPE[1]:.2f}, {BOX_SHAPE[2]:.2f})"
            f"·(thigh + shank) each way, s ≤ 1 the largest the leg reaches all of inside its joint ranges")


def is_file_ref(ref: str) -> bool:
    """True when ``model.robot`` names a robot file (a path) rather than a library id."""
    return ref.endswith(".json") or "/" in ref or "\\" in ref


def robot_ref(model: Model) -> str:
    """How the scenario names the model's robot: ``SEED``, a library id or a file's path."""
    if model.robot is None:
        return SEED
    return model.robot.ref or model.robot.id


def robot_label(model: Model) -> str:
    """A short name for the robot: "seed", the robot's name, or a file's name."""
    ref = robot_ref(model)
    if ref == SEED:
        return SEED
    return model.robot.name or (Path(ref).name if is_file_ref(ref) else ref)


def robot_file_path(model: Model) -> Path | None:
    """The absolute path of the model's robot file (None for the seed or a library robot)."""
    ref = robot_ref(model)
    if ref == SEED or not is_file_ref(ref):
        return None
    p = Path(ref)
    if not p.is_absolute() and model.robot.base_dir is not None:
        p = Path(model.robot.base_dir) / p
    return p.resolve()


def shared_values(model: Model) -> dict:
    """The fields a seed and a robot share (``SHARED_FIELDS``), by ``srbd.Model`` attribute."""
    return {f.model_attr: getattr(model, f.model_attr) for f in SHARED_FIELDS}


def model_with_robot(model: Model, ref: str, base_dir=None) -> Model:
    """``model`` with the robot ``ref`` (``SEED``, a library id or a robot file's path,
    relative to ``base_dir``) and its own numbers; the shared fields kept.  ``InputError``
    (naming ``model.robot``) when the robot cannot be had."""
    shared = shared_values(model)
    if ref == SEED:
        return Model(**shared)
    robot = _with_ref(resolve_robot(ref, base_dir), ref, base_dir)
    return robot_model(robot, **shared)


def robot_values(model_or_robot) -> dict[str, float]:
    """A robot's own numbers by ``ROBOT_FIELDS`` key (mass, inertia entries, stand height),
    of a robot model or of a ``Robot``."""
    r = model_or_robot.robot if isinstance(model_or_robot, Model) else model_or_robot
    out = {"mass": float(r.mass), "stand_height": float(r.stand_height)}
    for k, i in _INERTIA_INDEX.items():
        out[k] = float(r.inertia[i])
    return out


def named_robot(model: Model) -> Robot | None:
    """The robot as its library entry or file gives it (no overrides), or None if it is gone."""
    if model.robot is None:
        return None
    try:
        return resolve_robot(robot_ref(model), model.robot.base_dir)
    except InputError:
        return None


def overridden_boxes(model: Model) -> dict:
    """The legs whose kinematic box the scenario overrides: {leg: (lower, upper)}."""
    lower, upper = robot_boxes(model.robot)
    out = {}
    for i, leg in enumerate(LEGS):
        if not (np.allclose(model.foot_lower[i], lower[i], atol=1e-12)
                and np.allclose(model.foot_upper[i], upper[i], atol=1e-12)):
            out[leg] = (model.foot_lower[i].copy(), model.foot_upper[i].copy())
    return out


def model_with_robot_values(model: Model, values: dict[str, float]) -> Model:
    """A robot model with some of its own numbers changed (``ROBOT_FIELDS`` keys, checked
    against their rows; the inertia must stay positive definite, the stand height within
    the legs' reach).  Errors name the field's label."""
    if model.robot is None:
        raise InputError("model: the seed has no robot of its own numbers (choose a robot first)")
    r = model.robot
    inertia = list(r.inertia)
    mass, stand = r.mass, r.stand_height
    for key, v in values.items():
        field = STAND_HEIGHT if key == "stand_height" else FIELDS_BY_KEY[key]
        v = field.check(v)
        if key == "mass":
            mass = v
        elif key == "stand_height":
            stand = v
        else:
            inertia[_INERTIA_INDEX[key]] = v
    robot = dataclasses.replace(r, mass=mass, inertia=tuple(inertia), stand_height=stand)
    if stand == r.stand_height:  # the feet and the boxes stay
        return dataclasses.replace(model, mass=mass, inertia=robot.inertia_matrix, robot=robot)
    boxes = overridden_boxes(model)
    try:
        return robot_model(robot, boxes=boxes, **shared_values(model))
    except InputError as e:
        msg = str(e)
        if msg.startswith("legs.") and " is " in msg and ", so no" in msg:
            leg = msg[len("legs."):].split(":")[0]
            why = msg.split(" is ", 1)[1].split(", so no", 1)[0]
            raise InputError(f"stand height: at {stand:g} m the {leg} foot is {why}") from None
        raise


def model_with_robot_value(model: Model, key: str, value: float) -> Model:
    """``model_with_robot_values`` of one number."""
    return model_with_robot_values(model, {key: value})


def model_without_overrides(model: Model) -> Model:
    """The robot's own numbers again (as its entry or file gives them), shared fields kept."""
    return model_with_robot(model, robot_ref(model), model.robot.base_dir)


def model_rebased(model: Model, folder) -> Model:
    """The same model with its robot file named relative to ``folder`` (the folder a
    scenario is saved in); the seed and library robots unchanged."""
    path = robot_file_path(model)
    if path is None:
        return model
    folder = Path(folder).resolve()
    try:
        ref = Path(os.path.relpath(path, folder)).as_posix()
    except ValueError:  # another drive
        ref = str(path)
    robot = dataclasses.replace(model.robot, ref=ref, base_dir=str(folder))
    return dataclasses.replace(model, robot=robot)


# --------------------------------------------------------------------------------------
# What the Robot tab shows of a leg.

def box_scale(model: Model, leg: str) -> float | None:
    """The rule's scale ``s`` of a leg's kinematic box (None when the scenario overrides it)."""
    i = LEGS.index(leg)
    if leg in overridden_boxes(model):
        return None
    g = model.robot.leg(leg)
    return float((model.foot_upper[i][0] - model.foot_lower[i][0]) / (2.0 * BOX_SHAPE[0] * (g.thigh + g.shank)))


def _xyz(v) -> str:
    return "(" + ", ".join(f"{a:.3f}" for a in v) + ")"


def leg_lines(model: Model, leg: str) -> dict:
    """The Robot tab's description of a leg: ``geometry`` (lines of text), ``joints`` (rows
    (joint, range in degrees, torque limit N·m, speed limit rad/s) as text) and ``box``
    (lines: the kinematic box and how it was had)."""
    g = model.robot.leg(leg)
    i = LEGS.index(leg)
    foot = model.nominal_feet[i]
    geometry = [f"hip {_xyz(g.hip)} m", f"nominal foot {_xyz(foot)} m",
                f"abduction {g.abduction_offset:.3f} · thigh {g.thigh:.3f} · shank {g.shank:.3f} m",
                f"knee bends {g.knee} · foot radius {g.foot_radius:.3f} m"]
    if any(abs(a) > 1e-12 for a in g.hfe_offset):
        geometry.insert(3, f"hip flexion axis at ({g.hfe_offset[0]:.3f}, {g.hfe_offset[1]:.3f}) m from the hip")
    joints = []
    for name, j in zip(JOINTS, g.joints):
        free = j.upper - j.lower >= 2 * math.pi - 1e-9  # a full turn or more: no end stop
        joints.append((name, "no stop" if free else f"{math.degrees(j.lower):.0f} … {math.degrees(j.upper):.0f}",
                       f"{j.torque:.1f}", "–" if j.speed is None else f"{j.speed:.1f}"))
    lo, hi = model.foot_lower[i], model.foot_upper[i]
    box = [f"x [{lo[0]:.3f}, {hi[0]:.3f}] · y [{lo[1]:.3f}, {hi[1]:.3f}] · z [{lo[2]:.3f}, {hi[2]:.3f}] m"]
    s = box_scale(model, leg)
    box.append(f"set in the scenario (model.boxes.{leg})" if s is None else f"the rule (s = {s:.2f}): {BOX_RULE}")
    return {"geometry": geometry, "joints": joints, "box": box}


def inertia_entries(model: Model) -> tuple:
    """(xx, yy, zz, xy, xz, yz) of the model's inertia, kg·m²."""
    m = model.inertia
    return (m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2])


__all__ = ["SEED", "ROBOT_FIELDS", "STAND_HEIGHT", "BOX_RULE", "INERTIA_KEYS", "is_file_ref", "robot_ref",
           "robot_label", "robot_file_path", "model_with_robot", "robot_values", "model_with_robot_value",
           "model_with_robot_values", "model_without_overrides", "model_rebased", "leg_lines", "box_scale",
           "named_robot", "overridden_boxes", "shared_values", "inertia_entries"]
