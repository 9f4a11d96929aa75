"""The document: the scenario being edited, its file, its undo history and the plan
solved for it. Display-free (no tkinter): the panels of the window listen to it.

State
-----
* the edited scenario: ``name``, ``model``, ``timing``, ``initial``/``final`` poses, the
  gait ``cells`` (4, slots) bool and the solver ``settings`` (every key of
  ``solver_settings.SOLVER_SETTINGS``), plus the file's other keys (``extra``);
* ``path`` and the saved snapshot (``modified`` compares against it);
* ``plan``: the last solved result *with the exact scenario it solved*. It is current
  only while that scenario equals the edited one (``plan_current``); otherwise panels
  show it as out of date and never replay it as if it were current. Opening a
  scenario or starting a new one clears it; opening a result file restores its scenario.
* ``previous_plan``: the plan a new solve replaced (for a ghost to compare against);
  cleared with the plan when another scenario is opened.
* ``attempt``: the last solve that ended without converging but with a motion
  (``set_attempt``); the plan stays, and ``view_attempt()`` makes the attempt the
  plan, so a plan that did not converge can still be looked at (its result says so).

Listeners
---------
``subscribe(fn)`` registers ``fn(changes)``; ``changes`` is a frozenset of aspect names
(``ASPECTS``) saying what changed: ``"model"``, ``"timing"``, ``"grid"``, ``"poses"``,
``"settings"``, ``"terrain"``, ``"name"``, ``"file"`` (path or saved snapshot, so the title),
``"plan"`` (the plan or whether it is current), ``"attempt"`` (a solve ended
without converging), ``"history"`` (undo/redo labels),
``"loaded"`` (a new scenario replaced the old one).

Edits and undo
--------------
Every edit goes through a method here (``set_model``, ``set_timing``, ``set_pose``,
``set_cells``, ``set_setting``, ``set_terrain``, …) and becomes one undo step labelled for the Edit
menu. Consecutive edits passing the same ``merge`` key join one step (one paint drag
is one step); ``end_merge()`` closes it. A timing change keeps the cells that fall
beyond a shorter horizon, so shrinking then growing the total time brings them back.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .logic import Trajectory
from ..errors import InputError
from ..model.robot_choice import SEED, is_file_ref, model_rebased, model_with_robot
from ..schedule.gait import GaitGrid, Timing
from ..files.scenario import Pose, Scenario, scenario_from_dict
from ..files.solver_settings import SETTINGS_BY_KEY, default_settings, full_settings
from ..srbd import Model
from ..terrain.terrain import FLAT, Terrain

log = logging.getLogger(__name__)

ASPECTS = ("model", "timing", "grid", "poses", "settings", "terrain", "name", "file", "plan", "attempt", "history",
           "loaded")
UNDO_LIMIT = 200


def default_scenario() -> Scenario:
    """A new scenario: the default robot, 4 s of trot from (1, 1, 0.42) to (2, 1, 0.42)."""
    timing = Timing(4.0, 1.0, 0.25, 0.05)
    grid = GaitGrid(timing)
    grid.apply_preset("trot")
    return Scenario("untitled", Model(), timing, Pose((1.0, 1.0, 0.42), (0.0, 0.0, 0.0)),
                    Pose((2.0, 1.0, 0.42), (0.0, 0.0, 0.0)), grid)


def solve_key(scenario_dict: dict) -> dict:
    """What a plan depends on: the model, timing, poses, gait and every solver setting
    (not the name or other keys)."""
    d = {k: scenario_dict.get(k) for k in ("model", "timing", "initial", "final", "gait", "terrain")}
    d["solver"] = full_settings(scenario_dict.get("solver"))
    return d


@dataclass(frozen=True)
class _State:
    """One undoable snapshot of the edited scenario (values, never changed in place)."""

    name: str
    model: Model
    timing: Timing
    initial: Pose
    final: Pose
    cells: np.ndarray  # (4, slots) bool, read-only
    settings: tuple  # sorted (key, value) pairs
    memory: GaitGrid | None = None  # cells beyond a horizon that was shortened
    terrain: Terrain = FLAT  # the ground the scenario is planned over (``set_terrain``)

    def differences(self, other: "_State") -> set[str]:
        out = set()
        if self.name != other.name:
            out.add("name")
        if self.model != other.model:
            out.add("model")
        if self.timing != other.timing:
            out |= {"timing", "grid"}
        if self.initial != other.initial or self.final != other.final:
            out.add("poses")
        if self.cells.shape != other.cells.shape or not np.array_equal(self.cells, other.cells):
            out.add("grid")
        if self.settings != other.settings:
            out.add("settings")
        if self.terrain != other.terrain:
            out.add("terrain")
        return out


def _frozen(cells) -> np.ndarray:
    a = np.array(cells, dtype=bool)
    a.flags.writeable = False
    return a


@dataclass
class _Step:
    label: str
    before: _State
    after: _State
    merge: object = None


@dataclass
class Plan:
    """A solved motion: the result dict (``quadruped-gui/result@1``, arrays as lists or
    numpy), its ``trajectory`` and the ``key`` (``solve_key``) of the scenario it solved."""

    result: dict
    trajectory: Trajectory
    key: dict
    source: str = "solve"  # or the result file's path
    extra: dict = field(default_factory=dict)


class Document:
    """The edited scenario, its file, undo history and solved plan (see the module doc)."""

    def __init__(self, scenario: Scenario | None = None, path: str | None = None):
        self._listeners: list[Callable[[frozenset], None]] = []
        self._undo: list[_Step] = []
        self._redo: list[_Step] = []
        self._open_merge = None
        self.plan: Plan | None = None
        self.previous_plan: Plan | None = None
        self.attempt: Plan | None = None
        self._load(scenario or default_scenario(), path)

    # Listening -------------------------------------------------------------------------
    def subscribe(self, fn: Callable[[frozenset], None]) -> Callable[[], None]:
        """Call ``fn(changes)`` after every change; returns a function that unsubscribes."""
        self._listeners.append(fn)
        return lambda: self._listeners.remove(fn) if fn in self._listeners else None

    def _notify(self, changes) -> None:
        changes = frozenset(changes)
        if not changes:
            return
        for fn in list(self._listeners):
            try:
                fn(changes)
            except Exception:  # one broken panel must not stop the others
                log.exception("document listener %r failed", fn)

    # The edited scenario -------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._state.name

    @property
    def model(self) -> Model:
        return self._state.model

    @property
    def timing(self) -> Timing:
        return self._state.timing

    @property
    def terrain(self) -> Terrain:
        return self._state.terrain

    @property
    def initial(self) -> Pose:
        return self._state.initial

    @property
    def final(self) -> Pose:
        return self._state.final

    def pose(self, which: str) -> Pose:
        return {"initial": self._state.initial, "final": self._state.final}[which]

    @property
    def cells(self) -> np.ndarray:
        """(4, slots) bool, read-only (edit with ``set_cells``)."""
        return self._state.cells

    @property
    def grid(self) -> GaitGrid:
        """A copy of the gait grid."""
        return GaitGrid(self._state.timing, self._state.cells)

    @property
    def settings(self) -> dict:
        """Every solver setting (``solver_settings.SOLVER_SETTINGS`` keys)."""
        return dict(self._state.settings)

    def scenario(self) -> Scenario:
        """The edited scenario (a fresh object). Its ``solver`` key holds the settings
        when they differ from the defaults or the opened file had one."""
        extra = dict(self.extra)
        settings = self.settings
        if "solver" in extra or settings != default_settings():
            extra["solver"] = settings
        s = self._state
        return Scenario(s.name, s.model, s.timing, s.initial, s.final, self.grid, extra, s.terrain)

    def to_dict(self) -> dict:
        return self.scenario().to_dict()

    def portable_dict(self) -> dict:
        """``to_dict`` with a robot file named by its absolute path: what a solver in another
        process (or a recovery file) is given."""
        return self.scenario().to_dict(portable=True)

    # Files -----------------------------------------------------------------------------
    @property
    def modified(self) -> bool:
        return self.to_dict() != self._saved

    def _load(self, scenario: Scenario, path: str | None) -> None:
        extra = dict(scenario.extra)
        settings = full_settings(extra.get("solver"))
        self.extra = extra
        self.path = str(path) if path is not None else None
        self._state = _State(scenario.name, scenario.model, scenario.timing, scenario.initial,
                             scenario.final, _frozen(scenario.grid.cells), tuple(sorted(settings.items())),
                             terrain=scenario.terrain)
        self._undo.clear()
        self._redo.clear()
        self._open_merge = None
        self.plan = None
        self.previous_plan = None
        self.attempt = None
        self._saved = self.to_dict()

    def load(self, scenario: Scenario, path: str | None = None) -> None:
        """Replace the scenario (opened or new): no history, no plan, not modified."""
        self._load(scenario, path)
        self._notify(ASPECTS)

    def new(self) -> None:
        self.load(default_scenario(), None)

    def restore(self, scenario: Scenario, path: str | None, saved: Scenario | None) -> None:
        """Edits recovered after a kill: ``scenario`` is edited, ``path`` its file, and it
        is modified unless it equals ``saved`` (the file as it is now; None: no file)."""
        self._load(scenario, path)
        self._saved = saved.to_dict() if saved is not None else None
        self._notify(ASPECTS)

    def mark_saved(self, path: str) -> None:
        """The scenario was written to ``path`` (a first save names an untitled scenario)."""
        if self._state.name == "untitled":
            self._state = replace(self._state, name=Path(path).stem)
        self.path = str(path)
        self._saved = self.to_dict()
        self._notify({"file", "name"})

    # Edits -----------------------------------------------------------------------------
    def _edit(self, label: str, after: _State, merge=None) -> bool:
        before = self._state
        changes = before.differences(after)
        if not changes and after.memory is before.memory:
            return False
        if merge is not None and merge == self._open_merge and self._undo and self._undo[-1].merge == merge:
            self._undo[-1].after = after
        else:
            self._undo.append(_Step(label, before, after, merge))
            del self._undo[:-UNDO_LIMIT]
        self._open_merge = merge
        self._redo.clear()
        self._state = after
        self._notify(changes | {"history", "file", *self._plan_change()})
        return True

    def end_merge(self) -> None:
        """Close the current merged step (the paint button was released)."""
        self._open_merge = None

    @property
    def merging(self) -> bool:
        """True while a merged step is open (a drag or paint stroke not yet released)."""
        return self._open_merge is not None

    def set_name(self, name: str) -> bool:
        return self._edit("rename", replace(self._state, name=str(name)))

    def set_model(self, model: Model, label: str = "model") -> bool:
        return self._edit(label, replace(self._state, model=model))

    def set_robot(self, ref: str, base_dir=None) -> bool:
        """The robot ``ref`` (``"seed"``, a library id or a robot file's path, relative to
        ``base_dir``) with its own numbers, the fields both kinds share kept: one undo step
        ("robot unitree_go2").  ``InputError`` (nothing changed) when it cannot be had."""
        model = model_with_robot(self.model, ref, base_dir)
        name = Path(ref).name if ref != SEED and is_file_ref(ref) else ref
        return self.set_model(model, f"robot {name}")

    def stand_heights(self) -> dict[str, float]:
        """The CoM heights (m) at which the model stands at the start and the goal: its
        ``stand_height`` above the ground under each (the terrain's height there, or 0)."""
        h = self.model.stand_height
        out = {}
        for which, pose in (("initial", self.initial), ("final", self.final)):
            x, y = pose.position[0], pose.position[1]
            ground = 0.0 if self.terrain.is_flat else float(self.terrain.height(np.array([x]), np.array([y]))[0])
            out[which] = ground + h
        return out

    def set_stand_heights(self, label: str = "start and goal heights") -> bool:
        """The start's and the goal's CoM at ``stand_heights()``: one undo step for both."""
        s, z = self._state, self.stand_heights()
        poses = {w: replace(p, position=(p.position[0], p.position[1], round(z[w], 6)))
                 for w, p in (("initial", s.initial), ("final", s.final))}
        return self._edit(label, replace(s, **poses))

    def rebase_robot(self, folder) -> None:
        """A robot file named relative to ``folder`` (the scenario is saved there), in the
        edited scenario and its history alike; not an edit (the model stays equal)."""
        def rebased(state):
            return state if state.model.robot is None else replace(state, model=model_rebased(state.model, folder))

        self._state = rebased(self._state)
        for step in self._undo + self._redo:
            step.before, step.after = rebased(step.before), rebased(step.after)

    def set_pose(self, which: str, pose: Pose, merge=None, label: str | None = None) -> bool:
        """A new initial or final pose; edits with the same ``merge`` key join one step
        (one goal drag in the 3D view)."""
        if which not in ("initial", "final"):
            raise ValueError(which)
        return self._edit(label or f"{which} pose", replace(self._state, **{which: pose}), merge)

    def set_terrain(self, terrain: Terrain, label: str = "terrain", merge=None) -> bool:
        """A new terrain (a feature added, changed, moved, …): one undo step labelled
        ``label``; edits with the same ``merge`` key join one step (one drag of a feature)."""
        if not isinstance(terrain, Terrain):
            raise TypeError(f"expected a Terrain, got {type(terrain).__name__}")
        return self._edit(label, replace(self._state, terrain=terrain), merge)

    def set_setting(self, key: str, value) -> bool:
        setting = SETTINGS_BY_KEY[key]
        value = setting.check(value, setting.label)
        settings = dict(self._state.settings)
        settings[key] = value
        return self._edit(setting.label, replace(self._state, settings=tuple(sorted(settings.items()))))

    def set_cells(self, cells, label: str = "gait grid", merge=None) -> bool:
        cells = np.asarray(cells, dtype=bool)
        if cells.shape != self._state.cells.shape:
            raise InputError(f"gait: expected shape {self._state.cells.shape}, got {cells.shape}")
        return self._edit(label, replace(self._state, cells=_frozen(cells)), merge)

    def apply_preset(self, name: str, cycle: int | None = None) -> bool:
        """A preset on one cycle (0-based) or on all (``None``)."""
        grid = self.grid
        grid.apply_preset(name, cycle)
        where = "all cycles" if cycle is None else f"cycle {cycle + 1}"
        return self.set_cells(grid.cells, f"{name} on {where}")

    def clear_grid(self) -> bool:
        return self.set_cells(np.zeros_like(self._state.cells), "new grid")

    def set_timing(self, timing: Timing) -> bool:
        """A new timing; the cells follow by time, and cells beyond a shortened horizon are
        kept so that growing it again brings them back."""
        s = self._state
        if timing == s.timing:
            return False
        current = GaitGrid(s.timing, s.cells)
        record = current
        if s.memory is not None and s.memory.timing.total_time > s.timing.total_time + 1e-9:
            record = s.memory.copy()
            overlay = current.retimed(record.timing)
            starts = np.arange(record.timing.n_slots) * record.timing.gait_period
            inside = starts < s.timing.total_time - 1e-9
            record.cells[:, inside] = overlay.cells[:, inside]
        new = record.retimed(timing)
        memory = record if record.timing.total_time > timing.total_time + 1e-9 else None
        return self._edit("timing", replace(s, timing=timing, cells=_frozen(new.cells), memory=memory))

    # Undo ------------------------------------------------------------------------------
    @property
    def undo_label(self) -> str | None:
        return self._undo[-1].label if self._undo else None

    @property
    def redo_label(self) -> str | None:
        return self._redo[-1].label if self._redo else None

    def undo(self) -> bool:
        if not self._undo:
            return False
        step = self._undo.pop()
        self._redo.append(step)
        self._move_to(step.after, step.before)
        return True

    def redo(self) -> bool:
        if not self._redo:
            return False
        step = self._redo.pop()
        self._undo.append(step)
        self._move_to(step.before, step.after)
        return True

    def _move_to(self, current: _State, target: _State) -> None:
        self._open_merge = None
        self._state = target
        self._notify(current.differences(target) | {"history", "file", *self._plan_change()})

    # The plan --------------------------------------------------------------------------
    def key(self) -> dict:
        """``solve_key`` of the edited scenario, a robot file named by its absolute path as the
        solver is sent it (``portable_dict``; kept while the state is the same object: the
        replay asks for it on every frame)."""
        memo = getattr(self, "_key_memo", None)
        if memo is None or memo[0] is not self._state or memo[1] is not self.extra:
            memo = self._key_memo = (self._state, self.extra, solve_key(self.portable_dict()))
        return dict(memo[2])

    @property
    def plan_current(self) -> bool:
        """True when there is a plan and it was solved for exactly the edited scenario."""
        return self.plan is not None and self.plan.key == self.key()

    def _plan_change(self) -> set[str]:
        """{"plan"} when there is a plan: an edit may change whether it is current."""
        return {"plan"} if self.plan is not None else set()

    def set_plan(self, result: dict, solved: dict, source: str = "solve") -> Plan:
        """The result of a solve of the scenario ``solved`` (the dict that was sent)."""
        plan = Plan(result, Trajectory.from_result(result), solve_key(solved), source)
        if self.plan is not None:
            self.previous_plan = self.plan
        self.plan = plan
        changes = {"plan"}
        if self.attempt is not None:
            self.attempt = None
            changes.add("attempt")
        self._notify(changes)
        return plan

    def set_attempt(self, result: dict, solved: dict) -> Plan | None:
        """A solve of ``solved`` ended without converging but with a motion (``result``
        has its knots): kept as ``attempt`` beside the plan. None (nothing kept) when the
        result has no trajectory."""
        try:
            attempt = Plan(result, Trajectory.from_result(result), solve_key(solved), "attempt")
        except InputError:
            return None
        self.attempt = attempt
        self._notify({"attempt"})
        return attempt

    def view_attempt(self) -> Plan | None:
        """Make the attempt (a solve that did not converge) the plan, to look at it."""
        attempt = self.attempt
        if attempt is None:
            return None
        if self.plan is not None:
            self.previous_plan = self.plan
        self.plan, self.attempt = attempt, None
        self._notify({"plan", "attempt"})
        return attempt

    def clear_plan(self) -> None:
        if self.plan is not None:
            self.plan = None
            self._notify({"plan"})

    def open_result(self, result: dict, path: str) -> Plan:
        """A result file: its scenario replaces the edited one (not modified, no file
        path) and its plan is current. Raises ``InputError`` (the document unchanged)."""
        if "scenario" not in result:
            raise InputError("scenario: missing (the result file does not say what it solved)")
        scenario = result.get("scenario_obj")  # a validated result's, with its own robot numbers
        if scenario is None:
            try:
                scenario = scenario_from_dict(result["scenario"])
            except InputError as e:
                raise InputError(f"scenario: {e}") from None
        trajectory = Trajectory.from_result(result)
        self._load(scenario, None)
        self.plan = Plan(result, trajectory, self.key(), str(path))
        self._notify(ASPECTS)
        return self.plan
