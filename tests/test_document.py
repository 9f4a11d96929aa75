"""The window's document (display-free): edits, undo, files, and the plan it solved."""

import numpy as np
import pytest

from builders import EXAMPLES
from quadruped_gui.errors import InputError
from quadruped_gui.schedule.gait import Timing
from quadruped_gui.gui.document import Document, default_scenario, solve_key
from quadruped_gui.files.scenario import Pose, load_scenario
from quadruped_gui.srbd import Model


class Recorder:
    def __init__(self, doc):
        self.seen = []
        doc.subscribe(self.seen.append)

    def all(self):
        return set().union(*self.seen) if self.seen else set()


def fake_result(scenario_dict, n=5):
    t = np.linspace(0, 1, n)
    x = np.zeros((n, 25))
    x[:, 6] = 1.0
    return {"status": "optimal", "t": t.tolist(), "x": x.tolist(), "contact": np.ones((n, 4), bool).tolist(),
            "scenario": scenario_dict}


def test_edits_notify_what_changed_and_mark_modified():
    doc = Document()
    rec = Recorder(doc)
    assert not doc.modified
    assert doc.set_model(doc.model.replace(mass=20.0))
    assert {"model", "history", "file"} <= rec.seen[-1] and "grid" not in rec.seen[-1]
    assert doc.modified and doc.undo_label == "model"
    assert not doc.set_model(doc.model)  # no change: no step, no message
    assert len(rec.seen) == 1
    doc.set_pose("final", Pose((3.0, 1.0, 0.42)))
    assert "poses" in rec.seen[-1] and doc.final.position[0] == 3.0
    doc.set_setting("max_iter", 0)  # the same rule as files and the command line
    assert doc.settings["max_iter"] == 0 and doc.scenario().extra["solver"]["max_iter"] == 0
    with pytest.raises(InputError, match="max iterations"):
        doc.set_setting("max_iter", -1)


def test_undo_redo_every_kind_of_edit():
    doc = Document()
    start = doc.to_dict()
    doc.set_model(Model().replace(mass=12.0), "default")
    doc.set_model(doc.model.with_box_inertia(), "adjust I")
    doc.apply_preset("walk", 1)
    doc.set_pose("initial", Pose((2.0, 2.0, 0.5)))
    doc.set_setting("hessian", "limited-memory")
    doc.set_timing(Timing(2.0, 1.0, 0.25, 0.05))
    states = []
    while doc.undo_label:
        states.append(doc.to_dict())
        doc.undo()
    assert doc.to_dict() == start and not doc.modified
    assert not doc.undo()
    for s in reversed(states):
        doc.redo()
        assert doc.to_dict() == s
    assert not doc.redo()
    doc.undo()
    doc.set_name("other")  # a new edit drops the redo steps
    assert doc.redo_label is None


def test_a_paint_drag_is_one_undo_step():
    doc = Document()
    doc.clear_grid()
    cells = doc.cells.copy()
    for slot in range(5):  # one drag: five motion events
        cells[0, slot] = True
        doc.set_cells(cells, "paint", merge="drag-1")
    doc.end_merge()
    cells[1, 0] = True
    doc.set_cells(cells, "paint", merge="drag-2")
    doc.undo()
    assert doc.cells[0, :5].all() and not doc.cells[1].any()
    doc.undo()
    assert doc.undo_label == "new grid" and not doc.cells.any()


def test_shrinking_then_growing_the_time_restores_the_cells():
    doc = Document()  # 4 s, trot
    doc.set_cells(np.ones_like(doc.cells) & doc.cells, "x")
    cells = doc.cells.copy()
    cells[2, -3:] = False
    cells[0, -1] = True
    doc.set_cells(cells)
    painted = doc.cells.copy()
    doc.set_timing(Timing(2.0, 1.0, 0.25, 0.05))
    assert doc.cells.shape == (4, 8)
    short = doc.cells.copy()
    short[3, 0] = not short[3, 0]  # an edit while short is kept too
    doc.set_cells(short)
    doc.set_timing(Timing(4.0, 1.0, 0.25, 0.05))
    expected = painted.copy()
    expected[3, 0] = short[3, 0]
    np.testing.assert_array_equal(doc.cells, expected)
    # Through a different gait period as well: 4 → 2 s (slots of 0.5 s) → 4 s.
    doc.set_timing(Timing(2.0, 1.0, 0.5, 0.05))
    doc.set_timing(Timing(4.0, 1.0, 0.5, 0.05))
    np.testing.assert_array_equal(doc.cells[:, 4:], expected[:, 8::2])


def test_a_plan_is_current_only_for_the_scenario_it_solved():
    doc = Document()
    rec = Recorder(doc)
    sent = doc.to_dict()
    doc.set_plan(fake_result(sent), sent)
    assert doc.plan_current and "plan" in rec.seen[-1]
    doc.set_pose("final", Pose((2.5, 1.0, 0.42)))
    assert doc.plan is not None and not doc.plan_current and "plan" in rec.seen[-1]
    doc.undo()
    assert doc.plan_current
    doc.set_name("renamed")  # the name does not change the motion
    assert doc.plan_current
    doc.set_setting("max_iter", 20)  # the settings do
    assert not doc.plan_current
    # A result that arrives after an edit belongs to the scenario that was sent.
    doc.set_plan(fake_result(sent), sent)
    assert not doc.plan_current


def test_opening_or_new_clears_the_plan_and_history():
    doc = Document()
    doc.set_plan(fake_result(doc.to_dict()), doc.to_dict())
    doc.set_name("x")
    doc.load(load_scenario(EXAMPLES / "walk.json"), str(EXAMPLES / "walk.json"))
    assert doc.plan is None and doc.undo_label is None and not doc.modified
    doc.set_plan(fake_result(doc.to_dict()), doc.to_dict())
    doc.new()
    assert doc.plan is None and doc.path is None and doc.to_dict() == default_scenario().to_dict()


def test_open_result_restores_its_scenario():
    doc = Document()
    jump = load_scenario(EXAMPLES / "jump.json").to_dict()
    plan = doc.open_result(fake_result(jump), "jump.result.json")
    assert doc.to_dict() == load_scenario(EXAMPLES / "jump.json").to_dict()
    assert doc.plan is plan and doc.plan_current and not doc.modified and doc.path is None
    bad = fake_result(jump)
    bad["scenario"] = {"format": "nope"}
    with pytest.raises(InputError, match="scenario: format"):
        doc.open_result(bad, "bad.json")
    assert doc.plan is plan  # unchanged
    with pytest.raises(InputError, match="scenario: missing"):
        doc.open_result({"t": [0, 1]}, "x.json")


def test_saving_names_an_untitled_scenario():
    doc = Document()
    doc.set_model(Model().replace(mass=10.0))
    doc.mark_saved("/tmp/mine.json")
    assert doc.name == "mine" and not doc.modified and doc.path == "/tmp/mine.json"


def test_solve_key_ignores_the_name_and_fills_default_settings():
    d = default_scenario().to_dict()
    e = dict(d, name="other", solver={"hessian": "exact"})
    assert solve_key(d) == solve_key(e)
    assert solve_key(dict(d, solver={"max_iter": 3})) != solve_key(d)


def test_a_broken_listener_does_not_stop_the_others():
    doc = Document()
    doc.subscribe(lambda changes: 1 / 0)
    rec = Recorder(doc)
    doc.set_name("x")
    assert rec.seen


def test_a_new_plan_keeps_the_one_it_replaced_until_another_scenario_is_opened():
    doc = Document()
    sent = doc.to_dict()
    first = doc.set_plan(fake_result(sent), sent)
    assert doc.previous_plan is None
    second = doc.set_plan(fake_result(sent, 7), sent)
    assert doc.previous_plan is first and doc.plan is second
    doc.load(default_scenario())
    assert doc.plan is None and doc.previous_plan is None


def test_a_solve_that_did_not_converge_is_kept_aside_and_can_be_viewed():
    doc = Document()
    rec = Recorder(doc)
    sent = doc.to_dict()
    plan = doc.set_plan(fake_result(sent), sent)
    bad = dict(fake_result(sent, 6), status="max_iter")
    attempt = doc.set_attempt(bad, sent)
    assert "attempt" in rec.seen[-1] and doc.attempt is attempt and doc.plan is plan
    assert doc.set_attempt({"status": "failed"}, sent) is None  # no motion: nothing kept
    assert doc.attempt is attempt
    assert doc.view_attempt() is attempt
    assert doc.plan is attempt and doc.previous_plan is plan and doc.attempt is None
    assert {"plan", "attempt"} <= rec.seen[-1] and doc.plan_current
    doc.set_attempt(bad, sent)
    doc.set_plan(fake_result(sent), sent)  # a converged solve: the attempt is stale
    assert doc.attempt is None


def test_a_terrain_scenario_keeps_its_terrain_through_edits_save_and_the_plan_key():
    """The window does not edit the terrain yet, but it must never drop it: the edited
    scenario, its file and what a plan was solved for all carry it."""
    from terrains import KERB
    from quadruped_gui.files.scenario import scenario_from_dict
    from quadruped_gui.gui.document import solve_key

    d = default_scenario().to_dict()
    d["terrain"] = KERB
    doc = Document(scenario_from_dict(d))
    assert doc.to_dict()["terrain"] == scenario_from_dict(d).to_dict()["terrain"]
    assert not doc.modified
    doc.set_name("kerb edited")
    assert doc.to_dict()["terrain"] == scenario_from_dict(d).to_dict()["terrain"]
    assert not doc.scenario().terrain.is_flat
    flat = default_scenario().to_dict()
    assert solve_key(doc.to_dict())["terrain"] == doc.to_dict()["terrain"]
    assert solve_key(flat)["terrain"] is None
