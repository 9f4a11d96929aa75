"""Study files (``"format": "quadruped-gui/study@1"``): many candidates of one base scenario.

A study is a base scenario and what to vary::

    {"format": "quadruped-gui/study@1", "name": "walk_gaits",
     "base": "walk.json",                         # or the scenario object inline
     "vary": {"presets": [["walk", "walk"], "trot"],
              "timing.gait_period": [0.1, 0.25],
              "model.mass": [20, 30.42, 40]},
     "solver": {"max_iter": 300},                 # optional: for every candidate
     "timeout": 60}                               # optional: s per candidate

``vary`` keys are dotted keys of the scenario format (``model.feet.leg_height``,
``timing.dt``, ``final.position``, ``final.position.0`` for one element of a vector,
``presets``, ``gait``, ``solver.hessian``, …), and a terrain feature's number
(``terrain.features[0].height``, ``terrain.features[1].start.0``; the feature must be in
the base and have that field) or ``terrain.edge_smoothing``.  The candidates are the cartesian
product of the lists, in the study's key order (the last key varies fastest).  A
``presets`` value that is one move type (a string) means that move type in every
cycle; giving ``presets`` drops the base's ``gait`` rows and vice versa.  Every
candidate is validated like a scenario file when it is built: an invalid combination
is kept, with its message, and becomes an ``invalid`` row.
"""

from __future__ import annotations

import copy
import csv
import difflib
import io
import itertools
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..files import schema
from ..files.atomic import write_text_atomic
from ..errors import InputError
from ..schedule.gait import Timing
from ..files.scenario import load_json, load_validated, scenario_from_dict, solver_settings
from ..model.robot_model import ROBOT_ONLY_KEYS, SEED_SHAPE_KEYS, model_from_object

STUDY_FORMAT = schema.FORMATS["study"]

# Dotted keys of the scenario format a study may vary (from the format's one description,
# ``files/schema.py``); VECTORS also by element (".0").
_VECTORS = {"initial.position": 3, "initial.euler_zyx_deg": 3, "final.position": 3,
            "final.euler_zyx_deg": 3, "model.body_size": 3, "model.feet.lf_xy": 2}
SCENARIO_KEYS = tuple(schema.dotted_keys(schema.SCENARIO))
#: ``terrain.features[i].<field>`` and ``terrain.features[i].<field>.<j>`` (an xy field's x or y)
_FEATURE_KEY = re.compile(r"terrain\.features\[(\d+)\]\.([A-Za-z_]+)(?:\.(\d+))?")


def _feature_fields() -> dict:
    """{field key: its rule} over every feature kind (``terrain.KINDS``)."""
    from ..terrain import KINDS
    return {f.key: f.rule for cls in KINDS.values() for f in cls.FIELDS}


def _feature_key(key: str) -> list | None:
    """The path of a terrain feature's key, None when ``key`` is not one; ``InputError``
    naming ``vary.<key>`` for a field no feature has or an element of a non-vector."""
    m = _FEATURE_KEY.fullmatch(key)
    if not m:
        return None
    index, name, element = int(m.group(1)), m.group(2), m.group(3)
    fields = _feature_fields()
    if name not in fields or name == "kind":
        near = difflib.get_close_matches(name, list(fields), n=1)
        hint = f" (did you mean {near[0]}?)" if near else f"; a feature's numbers are {', '.join(sorted(fields))}"
        raise InputError(f"vary.{key}: {name!r} is not a field of a terrain feature{hint}")
    path = ["terrain", "features", index, name]
    if element is not None:
        if fields[name] not in ("xy", "size") or int(element) > 1:
            raise InputError(f"vary.{key}: {name} has no element {element} (only the x, y of a point or "
                             "size: .0 or .1)")
        path.append(int(element))
    return path


def check_feature_key(key: str, path: list, base: dict) -> None:
    """``InputError`` naming ``vary.<key>`` when the base has no such feature or the
    feature's kind has no such field."""
    from ..terrain import KINDS
    features = (base.get("terrain") or {}).get("features") or []
    index, name = path[2], path[3]
    if index >= len(features):
        raise InputError(f"vary.{key}: the base scenario's terrain has {len(features)} feature"
                         f"{'' if len(features) == 1 else 's'} (terrain.features[0] … [{len(features) - 1}])"
                         if features else f"vary.{key}: the base scenario has no terrain features")
    kind = features[index].get("kind")
    keys = [f.key for f in KINDS[kind].FIELDS] if kind in KINDS else []
    if name not in keys:
        raise InputError(f"vary.{key}: terrain.features[{index}] is a {kind} and has no {name} "
                         f"(its fields: {', '.join(keys)})")


def check_key(key) -> list:
    """The path of a dotted scenario key (``"final.position.0"`` → ``["final", "position", 0]``);
    ``InputError`` naming ``vary.<key>`` for a key that is not in the scenario format."""
    if not isinstance(key, str) or not key:
        raise InputError(f"vary: keys must be dotted scenario keys, got {key!r}")
    feature = _feature_key(key)
    if feature is not None:
        return feature
    if key == "terrain.edge_smoothing":
        return ["terrain", "edge_smoothing"]
    if key in SCENARIO_KEYS:
        return key.split(".")
    head, _, last = key.rpartition(".")
    if head in _VECTORS and last.isdigit() and int(last) < _VECTORS[head]:
        return head.split(".") + [int(last)]
    near = difflib.get_close_matches(key, SCENARIO_KEYS, n=1)
    if near:
        raise InputError(f"vary.{key}: not a key of the scenario format (did you mean {near[0]}?)")
    raise InputError(f"vary.{key}: not a key of the scenario format; use one of "
                     f"{', '.join(SCENARIO_KEYS)} (or an element such as final.position.0)")


@dataclass
class Candidate:
    """One point of a study: ``values`` {key: value} in study order, the scenario file's
    dict ``scenario``, and ``error`` (the validation message) when it is invalid."""

    index: int
    values: dict
    scenario: dict
    error: str | None = None

    @property
    def valid(self) -> bool:
        return self.error is None


@dataclass
class Study:
    """A parsed study: ``base`` (a scenario file's dict), ``vary`` [(key, [values])]."""

    name: str
    base: dict
    vary: list
    solver: dict = field(default_factory=dict)
    timeout: float | None = None
    path: Path | None = None

    @property
    def keys(self) -> list[str]:
        return [k for k, _ in self.vary]

    def __len__(self) -> int:
        n = 1
        for _, values in self.vary:
            n *= len(values)
        return n

    def candidates(self) -> list[Candidate]:
        """Every candidate, in study order (the last ``vary`` key varies fastest)."""
        resolved = scenario_from_dict(self.base).to_dict()
        out = []
        for i, combo in enumerate(itertools.product(*(v for _, v in self.vary))):
            values = dict(zip(self.keys, combo))
            d = build_candidate(self.base, resolved, values, self.solver)
            d["name"] = f"{self.name}-{i:04d}"
            error = None
            try:
                scenario_from_dict(d)
            except InputError as e:
                error = str(e)
            out.append(Candidate(i, values, d, error))
        return out


def _set(d: dict, resolved: dict, path: list, value) -> None:
    """Set ``d[path]``, copying missing parents from the resolved base scenario (an int
    in the path is a list's element: a vector's, or a terrain feature's)."""
    node, ref = d, resolved
    for i, part in enumerate(path[:-1]):
        if isinstance(part, int):
            ref = ref[part] if isinstance(ref, list) and part < len(ref) else None
            node = node[part]
            continue
        ref = ref.get(part) if isinstance(ref, dict) else None
        if not isinstance(node.get(part), (dict, list)):
            node[part] = copy.deepcopy(ref) if isinstance(ref, (dict, list)) else {}
        node = node[part]
    node[path[-1]] = copy.deepcopy(value)


def build_candidate(base: dict, resolved: dict, values: dict, solver: dict | None = None) -> dict:
    """The scenario file's dict of the base with ``values`` {dotted key: value} applied."""
    d = copy.deepcopy(base)
    if solver:
        d["solver"] = {**d.get("solver", {}), **solver}
    for key, value in values.items():
        path = check_key(key)
        if path[0] == "presets":
            d.pop("gait", None)
        elif path[0] == "gait":
            d.pop("presets", None)
        _set(d, resolved, path, value)
    if "model.robot" in values:
        _switch_robot(d, values)
    if isinstance(d.get("presets"), str):  # one move type: every cycle
        t = d.get("timing", {})
        try:
            timing = Timing(*(t[k] for k in ("total_time", "cycle_period", "gait_period", "dt")))
            d["presets"] = [d["presets"]] * timing.n_cycles
        except (InputError, KeyError, TypeError):
            pass  # the timing's own message is reported by the validation
    return d


def _varies_height(values: dict, pose: str) -> bool:
    return any(k in values for k in (f"{pose}.position", f"{pose}.position.2"))


def _switch_robot(d: dict, values: dict) -> None:
    """A candidate whose ``model.robot`` varies: the base's numbers of its own robot leave the
    model (mass, inertia, the seed's box shape, a robot's stand height, legs and boxes), unless
    the study varies them too, so each candidate is the named robot as it is; the shared fields
    (friction, gravity, swing, …) stay.  Its start and goal heights become the robot's stand
    height unless the study varies them.  A robot that cannot be read is left for the
    validation to report."""
    model = d.get("model")
    if not isinstance(model, dict):
        return
    for k in ("mass", "inertia") + SEED_SHAPE_KEYS + ROBOT_ONLY_KEYS:
        if not any(v == f"model.{k}" or v.startswith(f"model.{k}.") for v in values):
            model.pop(k, None)
    try:
        height = model_from_object(model).stand_height
    except InputError:
        return
    for pose in ("initial", "final"):
        p = d.get(pose)
        if not _varies_height(values, pose) and isinstance(p, dict) and isinstance(p.get("position"), list) \
                and len(p["position"]) == 3:
            p["position"] = [p["position"][0], p["position"][1], height]


def _absolute_robot(model, folder) -> None:
    """A robot file named relative to ``folder`` named by its absolute path (in place)."""
    if isinstance(model, dict) and isinstance(model.get("robot"), str):
        model["robot"] = _absolute_ref(model["robot"], folder)


def _absolute_ref(ref, folder):
    if isinstance(ref, str) and (ref.endswith(".json") or "/" in ref) and not Path(ref).is_absolute():
        return str((Path(folder) / ref).resolve())
    return ref


def _valid_scenario_dict(d, folder=None) -> dict:
    scenario_from_dict(d, folder)
    return copy.deepcopy(d)


def study_from_dict(d, base_dir: str | os.PathLike = ".") -> Study:
    """Validate a parsed study file; ``InputError`` names the study key at fault."""
    if not isinstance(d, dict):
        raise InputError("study: expected a JSON object")
    schema.check_file(d, "study")  # the format, and no key the format does not know (base's too)
    schema.check_free_text(d)
    name = d.get("name", "study")
    if not isinstance(name, str) or not name:
        raise InputError(f"name: expected a non-empty string, got {name!r}")
    if "base" not in d:
        raise InputError("base: missing (a scenario object, or the path of a scenario file)")
    base = d["base"]
    if isinstance(base, str):
        path = Path(base_dir) / base
        base = load_validated(path, "scenario file (base)",
                              lambda b: _valid_scenario_dict(b, path.resolve().parent))
        _absolute_robot(base.get("model"), path.resolve().parent)
    elif isinstance(base, dict):
        try:
            scenario_from_dict(base, base_dir)
        except InputError as e:
            raise InputError(f"base.{e}") from None
        base = copy.deepcopy(base)
        _absolute_robot(base.get("model"), base_dir)
    else:
        raise InputError(f"base: expected a scenario object or a file path, got {type(base).__name__}")
    vary = d.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise InputError("vary: expected an object of dotted scenario keys, each with a list of values")
    items = []
    for key, values in vary.items():
        path = check_key(key)
        if path[0] == "terrain" and path[1] == "features":
            check_feature_key(key, path, base)
        if not isinstance(values, list) or not values:
            raise InputError(f"vary.{key}: expected a non-empty list of values, got {values!r}")
        if key == "model.robot":  # robot files relative to the study file
            values = [_absolute_ref(v, base_dir) for v in values]
        items.append((key, values))
    solver = {}
    if "solver" in d:
        try:
            solver = solver_settings(d["solver"])
        except InputError as e:
            raise InputError(str(e)) from None
    timeout = d.get("timeout")
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                or not timeout > 0):
        raise InputError(f"timeout: expected a positive number of seconds, got {timeout!r}")
    return Study(name, base, items, solver, None if timeout is None else float(timeout))


def load_study(path: str | os.PathLike) -> Study:
    """Read and validate a study file; the base path is relative to the study file."""
    path = Path(path)
    d = load_json(path, "study file")
    try:
        study = study_from_dict(d, path.parent)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None
    study.path = path
    return study


def encode(value) -> str:
    """A varied value as it appears in a CSV cell (compact JSON)."""
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False)


# --------------------------------------------------------------------------------------
# Running a study.

#: The CSV columns after ``index`` and the varied keys.
RESULT_COLUMNS = ("status", "iterations", "objective", "solve_seconds", "max_violation",
                  "max_pos_defect_m", "max_rot_defect_deg", "effort", "message")
DEFAULT_TIMEOUT = 300.0


def run_study(study: Study, runner, time_limit: float | None = None, keep_dir: str | os.PathLike | None = None,
              on_row=None, should_stop=None, check: bool = True) -> tuple[list[dict], bool]:
    """Solve every candidate of ``study`` on ``runner`` (a ``batch.Runner``).

    Returns ``(rows, stopped)``: the finished rows in study order (each the candidate's
    ``index``, ``values`` and the ``batch.ROW_FIELDS``, plus ``result_file`` with
    ``keep_dir``), and whether ``should_stop()`` ended it early.  Invalid candidates
    are rows at once; ``on_row(row)`` is called as each row is known.  ``time_limit``
    (s per candidate) defaults to the study's ``timeout``, else ``DEFAULT_TIMEOUT``.
    ``check=False`` skips the RK4 check (the defect columns stay empty).
    """
    from .batch import Task, row as make_row
    from ..files.scenario import write_json_atomic

    limit = time_limit if time_limit is not None else (study.timeout or DEFAULT_TIMEOUT)
    cands = study.candidates()
    done: dict[int, dict] = {}
    keep = Path(keep_dir) if keep_dir is not None else None
    if keep is not None:
        keep.mkdir(parents=True, exist_ok=True)

    def record(cand, r):
        r = dict(r)
        result = r.pop("result", None)
        r["index"], r["values"] = cand.index, cand.values
        if keep is not None and result is not None:
            path = keep / f"{cand.scenario['name']}.result.json"
            write_json_atomic(path, result)
            r["result_file"] = str(path)
        done[cand.index] = r
        if on_row is not None:
            on_row(r)

    for c in cands:
        if not c.valid:
            record(c, make_row("invalid", c.error))
    tasks = [Task(c.index, c.scenario, limit, want_result=keep is not None, check=check)
             for c in cands if c.valid]
    by_index = {c.index: c for c in cands}
    _, stopped = runner.run(tasks, on_row=lambda task, r: record(by_index[task.index], r),
                            should_stop=should_stop)
    return [done[i] for i in sorted(done)], stopped


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if value != value else repr(value)
    return str(value)


def csv_header(keys: list[str], keep: bool = False) -> list[str]:
    return ["index", *keys, *RESULT_COLUMNS] + (["result_file"] if keep else [])


def csv_row(r: dict, keys: list[str], keep: bool = False) -> list[str]:
    cells = [str(r["index"]), *(encode(r["values"][k]) for k in keys),
             *(_cell(r.get(c)) for c in RESULT_COLUMNS)]
    return cells + ([r.get("result_file", "")] if keep else [])


def write_csv_atomic(path: str | os.PathLike, keys: list[str], rows: list[dict], keep: bool = False) -> None:
    """The rows (in the order given) as a CSV file, written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(csv_header(keys, keep))
    for r in rows:
        w.writerow(csv_row(r, keys, keep))
    write_text_atomic(path, buf.getvalue())



def summary(rows: list[dict], total: int, seconds: float, where: str, stopped: bool) -> str:
    """One line: how many rows of each status, the wall time, the best converged objective."""
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    parts = ", ".join(f"{n} {s}" for s, n in sorted(counts.items(), key=lambda kv: -kv[1]))
    conv = [r for r in rows if r["status"] in ("optimal", "acceptable")]
    best = ""
    if conv:
        b = min(conv, key=lambda r: r["objective"])
        best = f"; lowest objective {b['objective']:.6g} (index {b['index']})"
    head = (f"stopped: {len(rows)} of {total} candidates finished" if stopped
            else f"{total} candidates")
    return f"{head}: {parts or 'none'} in {seconds:.1f} s on {where}{best}"
