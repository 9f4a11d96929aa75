"""Scenario files (``"format": "quadruped-gui/scenario@1"``): read, validate, write.

A scenario is everything the user designs: the robot, the timing, the start and goal
poses, the gait grid and the ground (``terrain``, ``terrain.format``; flat when absent).  Every problem in a file is reported as one ``InputError``
whose message names the key (``model.inertia.xy: expected a number``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import write_text_atomic
from . import schema
from ..errors import InputError
from ..schedule.gait import GaitGrid, Timing
from ..model.fields import model_from_dict, model_to_dict  # noqa: F401  (the file's model object)
from ..model.robot_model import model_from_object, model_to_object
from .solver_settings import HESSIANS, LINEAR_SOLVERS, TRANSCRIPTIONS, validate_settings  # noqa: F401  (for other modules)
from ..srbd import Model, euler_zyx_to_quat
from ..terrain import FLAT, Terrain, terrain_from_dict, terrain_to_dict

SCENARIO_FORMAT = schema.FORMATS["scenario"]
#: Keys a scenario may hold beyond the motion itself, kept in ``Scenario.extra``.
OPTIONAL_KEYS = ("description", "notes", "solver")


@dataclass(frozen=True)
class Pose:
    """A body pose: CoM ``position`` (3,) world m, ``euler_zyx_deg`` (z, y, x) degrees."""

    position: tuple = (1.0, 1.0, 0.42)
    euler_zyx_deg: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "position", _floats("position", self.position, 3))
        object.__setattr__(self, "euler_zyx_deg", _floats("euler_zyx_deg", self.euler_zyx_deg, 3))

    @property
    def quat(self) -> np.ndarray:
        return euler_zyx_to_quat(self.euler_zyx_deg)

    def to_dict(self) -> dict:
        return {"position": list(self.position), "euler_zyx_deg": list(self.euler_zyx_deg)}


@dataclass
class Scenario:
    """A designed motion; ``grid`` is the 4 × slots contact grid of ``timing``."""

    name: str
    model: Model
    timing: Timing
    initial: Pose
    final: Pose
    grid: GaitGrid
    extra: dict = field(default_factory=dict)  # the optional keys: "solver", "description", "notes"
    terrain: Terrain = FLAT  # the ground (``terrain``; flat at z = 0 when the file has no ``terrain``)

    def to_dict(self, portable: bool = False, folder=None) -> dict:
        """The scenario file's object. A robot file named by a relative path is written, with
        ``portable``, as its absolute path (for a scenario sent to another process); with
        ``folder``, relative to the folder the file is written to."""
        d = {"format": SCENARIO_FORMAT, "name": self.name,
             "model": model_to_object(self.model, portable, folder),
             "timing": self.timing.to_dict(), "initial": self.initial.to_dict(),
             "final": self.final.to_dict(), "gait": self.grid.to_strings()}
        if not self.terrain.is_flat:
            d["terrain"] = terrain_to_dict(self.terrain)
        for k, v in self.extra.items():
            d.setdefault(k, v)
        return d


def _floats(key: str, value, n: int) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise InputError(f"{key}: expected a list of {n} numbers, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise InputError(f"{key}: expected {n} finite numbers, got {value!r}")
        out.append(float(v))
    return tuple(out)


def _num(key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise InputError(f"{key}: expected a number, got {value!r}")
    return float(value)


def _obj(key: str, value) -> dict:
    if not isinstance(value, dict):
        raise InputError(f"{key}: expected an object, got {type(value).__name__}")
    return value


def _need(d: dict, key: str, path: str):
    if key not in d:
        raise InputError(f"{path}{key}: missing")
    return d[key]


def _pose(d, key: str) -> Pose:
    d = _obj(key, d)
    pos = _floats(f"{key}.position", _need(d, "position", f"{key}."), 3)
    eul = _floats(f"{key}.euler_zyx_deg", d.get("euler_zyx_deg", [0.0, 0.0, 0.0]), 3)
    return Pose(pos, eul)


def solver_settings(d) -> dict:
    """The optional ``solver`` object of a scenario, checked against
    ``solver_settings.SOLVER_SETTINGS`` (errors name ``solver.<key>``)."""
    return validate_settings(d, "solver")


def scenario_from_dict(d, base_dir=None, model: Model | None = None) -> Scenario:
    """Validate a parsed scenario file; raises ``InputError`` naming the key at fault.
    A robot file named by a relative path (``model.robot``) is found in ``base_dir`` (the
    scenario file's folder); ``model``, when given, is used instead of reading ``model``
    (a result's resolved model, which stands alone)."""
    d = _obj("scenario", d)
    schema.check_file(d, "scenario")  # the format, and no key the format does not know
    schema.check_free_text(d)
    name = d.get("name", "untitled")
    if not isinstance(name, str):
        raise InputError(f"name: expected a string, got {name!r}")
    if model is None:
        model = model_from_object(d["model"], base_dir) if "model" in d else Model()
    t = _obj("timing", _need(d, "timing", ""))
    try:
        timing = Timing(*(_num(f"timing.{k}", _need(t, k, "timing."))
                          for k in ("total_time", "cycle_period", "gait_period", "dt")))
    except InputError as e:
        msg = str(e)
        for field_name, key in (("total time", "total_time"), ("cycle period", "cycle_period"),
                                ("gait period", "gait_period"), ("dt", "dt")):
            if msg.startswith(field_name + ":"):
                msg = f"timing.{key}" + msg[len(field_name):]
                break
        raise InputError(msg if msg.startswith("timing.") else f"timing: {msg}") from None
    initial = _pose(_need(d, "initial", ""), "initial")
    final = _pose(_need(d, "final", ""), "final")
    if "gait" in d:
        grid = GaitGrid.from_strings(timing, d["gait"])
    elif "presets" in d:
        presets = d["presets"]
        if not isinstance(presets, list):
            raise InputError(f"presets: expected a list of move types, got {presets!r}")
        grid = GaitGrid.from_presets(timing, presets)
    else:
        raise InputError("gait: missing (give \"gait\" rows or \"presets\", one per cycle)")
    terrain = terrain_from_dict(d["terrain"]) if "terrain" in d else FLAT
    for key, pose in (("initial", initial), ("final", final)):
        if terrain.is_flat and pose.position[2] <= 0.0:
            raise InputError(f"{key}.position: the CoM must be above the ground (z > 0), "
                             f"got z = {pose.position[2]:g}")
    extra = {k: d[k] for k in OPTIONAL_KEYS if k in d}
    if "solver" in extra:
        extra["solver"] = solver_settings(extra["solver"])
    return Scenario(name, model, timing, initial, final, grid, extra, terrain)


def load_json(path: str | os.PathLike, what: str = "file") -> dict:
    """Read a JSON file; unreadable or malformed files raise ``InputError``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({e})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None


def load_validated(path: str | os.PathLike, what: str, validate):
    """``validate(parsed JSON)`` of a file; any problem becomes an ``InputError`` naming the file."""
    d = load_json(path, what)
    try:
        return validate(d)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None


def load_scenario(path: str | os.PathLike) -> Scenario:
    folder = Path(path).resolve().parent
    return load_validated(path, "scenario file", lambda d: scenario_from_dict(d, folder))


def write_json_atomic(path: str | os.PathLike, data: dict) -> None:
    """Write JSON so that the file is either the old one or the complete new one.

    The file gets the usual permissions of a new file (0666 less the umask, so 0644
    under umask 022), not the 0600 of ``mkstemp``'s temporary.
    """
    write_text_atomic(path, json.dumps(data, indent=1, allow_nan=False) + "\n")


def save_scenario(path: str | os.PathLike, scenario: Scenario) -> None:
    write_json_atomic(path, scenario.to_dict(folder=Path(path).resolve().parent))
