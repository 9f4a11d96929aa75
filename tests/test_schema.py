"""Unknown keys refused at every level of scenario, result and study files (files/schema.py)."""
import copy
import json
import subprocess
import sys

import pytest

from builders import EXAMPLES, ROOT
from plans import stepped_plan
from quadruped_gui.errors import InputError
from quadruped_gui.files import schema
from quadruped_gui.files.results import file_dict, load_result, validate_result
from quadruped_gui.files.scenario import load_scenario, scenario_from_dict
from quadruped_gui.model.fields import MODEL_FIELDS
from quadruped_gui.studies.study import SCENARIO_KEYS, load_study, study_from_dict


def walk() -> dict:
    return json.loads((EXAMPLES / "walk.json").read_text())


def with_model(d: dict) -> dict:
    """``d`` with every object of the model present (inertia, feet) and a solver object."""
    d = copy.deepcopy(d)
    d["model"] = {"mass": 30.0, "inertia": {k: v for k, v in zip(("xx", "yy", "zz", "xy", "xz", "yz"),
                                                                 (1.0, 2.0, 2.5, 0.0, 0.0, 0.0))},
                  "feet": {"leg_height": 0.34}}
    d["solver"] = {"max_iter": 50}
    return d


def object_paths(node, path=()):
    """The paths of every object of a schema tree (not below MapOf or FREE)."""
    yield path
    for k, sub in node.items():
        if isinstance(sub, dict):
            yield from object_paths(sub, path + (k,))


def put(d: dict, path: tuple, key: str, value=1) -> dict:
    d = copy.deepcopy(d)
    node = d
    for p in path:
        node = node[p]
    node[key] = value
    return d


def test_every_example_and_study_loads():
    for path in sorted(EXAMPLES.glob("*.json")):
        load_scenario(path)
    for path in sorted((EXAMPLES / "studies").glob("*.json")):
        load_study(path)


@pytest.mark.parametrize("path", [p for p in object_paths(schema.SCENARIO)], ids=lambda p: ".".join(p) or "top")
def test_an_unknown_key_in_any_object_of_a_scenario_is_refused(path):
    d = with_model(walk())
    for depth in range(1, len(path) + 1):  # the objects above it exist in the file
        assert isinstance(eval_path(d, path[:depth]), dict), path
    where = "".join(p + "." for p in path)
    with pytest.raises(InputError) as e:
        scenario_from_dict(put(d, path, "zq_unknown"))
    assert str(e.value).startswith(f"{where}zq_unknown: unknown key"), e.value


def eval_path(d, path):
    for p in path:
        d = d[p]
    return d


@pytest.mark.parametrize("path, key, message", [
    ((), "finall", "finall: unknown key (did you mean final?)"),
    (("final",), "positon", "final.positon: unknown key (did you mean final.position?)"),
    (("timing",), "dtt", "timing.dtt: unknown key (did you mean timing.dt?)"),
    (("model",), "masss", "model.masss: unknown key (did you mean model.mass?)"),
    (("model", "inertia"), "ixz", "model.inertia.ixz: unknown key (did you mean model.inertia.xz?)"),
    (("model", "feet"), "leg_heigth", "model.feet.leg_heigth: unknown key (did you mean model.feet.leg_height?)"),
    (("solver",), "hesian", "solver.hesian: unknown key (did you mean solver.hessian?)"),
    ((), "terain", "terain: unknown key (did you mean terrain?)"),
    ((), "volcano", "volcano: unknown key (expected one of format, name, description, notes, model,"),
])
def test_a_misspelt_key_is_named_with_the_nearest_known_key(path, key, message):
    with pytest.raises(InputError) as e:
        scenario_from_dict(put(with_model(walk()), path, key))
    assert str(e.value).startswith(message), e.value


def test_free_text_stays_allowed_and_is_kept():
    d = walk()
    d["description"] = "my walk"
    d["notes"] = {"who": "me", "tried": [1, 2, {"any": "thing"}]}
    s = scenario_from_dict(d)
    assert s.to_dict()["notes"] == d["notes"] and s.to_dict()["description"] == "my walk"
    assert scenario_from_dict(s.to_dict()).to_dict() == s.to_dict()
    with pytest.raises(InputError, match="notes: expected an object"):
        scenario_from_dict({**walk(), "notes": "text"})
    with pytest.raises(InputError, match="description: expected a string"):
        scenario_from_dict({**walk(), "description": 3})


@pytest.mark.parametrize("kind, fmt", [("scenario", "quadruped-gui/scenario@2"),
                                       ("result", "quadruped-gui/result@7"),
                                       ("study", "quadruped-gui/study@2")])
def test_a_file_of_a_newer_format_says_so(kind, fmt):
    d = {"format": fmt, "a_key_of_the_future": 1}
    read = {"scenario": scenario_from_dict, "result": validate_result, "study": study_from_dict}[kind]
    with pytest.raises(InputError) as e:
        read(d)
    assert str(e.value) == (f"format: {fmt} was written by a newer quadruped-gui (this one reads "
                            f"{schema.FORMATS[kind]}); update quadruped-gui to open it")


def test_another_of_our_formats_is_named():
    with pytest.raises(InputError, match=r"expected 'quadruped-gui/scenario@1', got 'quadruped-gui/result@1' "
                                         r"\(a result file, not a scenario file\)"):
        scenario_from_dict({"format": "quadruped-gui/result@1"})
    with pytest.raises(InputError, match="format: expected 'quadruped-gui/scenario@1', got None"):
        scenario_from_dict({})


def test_the_study_vary_keys_come_from_the_schema():
    for f in MODEL_FIELDS:  # every field of the model, as files spell it (without an index)
        assert f.file_key.split("[")[0] in SCENARIO_KEYS
    assert "solver.linear_solver" in SCENARIO_KEYS and "format" not in SCENARIO_KEYS
    with pytest.raises(InputError, match=r"vary.model.masss: not a key of the scenario format \(did you mean "
                                         r"model.mass\?\)"):
        study_from_dict({"format": "quadruped-gui/study@1", "base": walk(), "vary": {"model.masss": [1]}})


@pytest.mark.parametrize("study, message", [
    ({"vary": {"model.mass": [1]}, "timout": 3}, "timout: unknown key (did you mean timeout?)"),
    ({"vary": {"model.mass": [1]}, "solver": {"max_iters": 3}},
     "solver.max_iters: unknown key (did you mean solver.max_iter?)"),
    ({"vary": {"model.mass": [1]}, "bsae": {}}, "bsae: unknown key (did you mean base?)"),
])
def test_a_study_refuses_unknown_keys_at_every_level(study, message):
    d = {"format": "quadruped-gui/study@1", "base": walk(), **study}
    with pytest.raises(InputError) as e:
        study_from_dict(d)
    assert str(e.value).startswith(message), e.value


def test_a_study_refuses_an_unknown_key_of_its_base(tmp_path):
    bad = put(walk(), ("final",), "positon")
    with pytest.raises(InputError) as e:
        study_from_dict({"format": "quadruped-gui/study@1", "base": bad, "vary": {"model.mass": [1]}})
    assert str(e.value).startswith("base.final.positon: unknown key (did you mean base.final.position?)")
    (tmp_path / "base.json").write_text(json.dumps(bad))
    (tmp_path / "s.json").write_text(json.dumps({"format": "quadruped-gui/study@1", "base": "base.json",
                                                 "vary": {"model.mass": [1]}}))
    with pytest.raises(InputError, match=r"base.json: final.positon: unknown key"):
        load_study(tmp_path / "s.json")


def result_file() -> dict:
    return json.loads(json.dumps(file_dict(stepped_plan())))


@pytest.mark.parametrize("path, key, message", [
    ((), "statuss", "statuss: unknown key (did you mean status?)"),
    (("problem",), "variabls", "problem.variabls: unknown key (did you mean problem.variables?)"),
    (("model",), "masss", "model.masss: unknown key (did you mean model.mass?)"),
    (("scenario", "final"), "positon", "scenario.final.positon: unknown key (did you mean scenario.final.position?)"),
    (("scenario",), "finall", "scenario.finall: unknown key (did you mean scenario.final?)"),
    (("initial",), "eulr", "initial.eulr: unknown key"),
])
def test_a_result_refuses_unknown_keys_at_every_level(path, key, message):
    d = result_file()
    validate_result(d)  # as written: accepted
    with pytest.raises(InputError) as e:
        validate_result(put(d, path, key))
    assert str(e.value).startswith(message), e.value


def test_a_result_keeps_its_data_keyed_objects_open():
    d = result_file()
    d["violations"]["a_group_of_later"] = 0.0  # the groups are the solver's, not the format's
    d["notes"] = {"anything": [1]}
    assert validate_result(d)["violations"]["a_group_of_later"] == 0.0


def test_a_key_registered_later_is_known_to_scenarios_and_the_results_that_embed_them(monkeypatch):
    monkeypatch.setitem(schema.SCENARIO, "terrain", {"friction": schema.VALUE})
    assert "terrain.friction" in schema.dotted_keys(schema.SCENARIO)
    schema.check_keys({"terrain": {"friction": 0.5}}, schema.SCENARIO)
    with pytest.raises(InputError, match=r"scenario.terrain.frictoin: unknown key \(did you mean scenario.terrain.friction"):
        schema.check_keys({"scenario": {"terrain": {"frictoin": 0.5}}}, schema.RESULT)
    monkeypatch.delitem(schema.SCENARIO, "terrain")
    schema.register("scenario", "terrain", {"kind": schema.VALUE})  # the public way
    try:
        schema.register("scenario", "terrain.slope", schema.VALUE)
        schema.check_keys({"base": {"terrain": {"kind": "flat", "slope": 0}}}, schema.STUDY)
        with pytest.raises(ValueError, match="terrain.slope.x"):
            schema.register("scenario", "terrain.slope.x")
    finally:
        del schema.SCENARIO["terrain"]


def test_the_window_document_refuses_a_result_whose_scenario_has_an_unknown_key():
    from quadruped_gui.gui.document import Document

    doc = Document()
    before = doc.to_dict()
    d = result_file()
    d["scenario"]["final"]["positon"] = [1, 2, 3]
    with pytest.raises(InputError, match=r"scenario: final.positon: unknown key \(did you mean final.position\?\)"):
        doc.open_result(d, "r.json")
    assert doc.to_dict() == before and doc.plan is None


def run_solve(path):
    return subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(path), "--quiet"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_cli_solve_refuses_the_misspelt_scenario_of_the_issue(tmp_path):
    """The scenario that solved with exit 0: "finall", "terrain", final.positon, timing.dtt, model.masss."""
    d = walk()
    d["finall"] = d["final"]
    d["terrain"] = "flat"
    d["final"]["positon"] = [2, 2, 0.42]
    d["timing"]["dtt"] = 0.1
    d["model"] = {"masss": 30}
    p = tmp_path / "typos.json"
    fixes = [("timing.dtt: unknown key (did you mean timing.dt?)", lambda: d["timing"].pop("dtt")),
             ("final.positon: unknown key (did you mean final.position?)", lambda: d["final"].pop("positon")),
             ("finall: unknown key (did you mean final?)", lambda: d.pop("finall")),
             ("model.masss: unknown key (did you mean model.mass?)", lambda: d.pop("model")),
             # a known key since the terrain was wired: its value is checked after every key
             ("terrain: expected an object, got 'flat'", lambda: d.pop("terrain"))]
    for message, fix in fixes:  # in file order, one at a time
        p.write_text(json.dumps(d))
        r = run_solve(p)
        assert r.returncode == 2, r.stdout + r.stderr
        assert f"{p}: {message}" in r.stderr and "Traceback" not in r.stderr, r.stderr
        fix()
    assert scenario_from_dict(d).to_dict() == load_scenario(EXAMPLES / "walk.json").to_dict()


@pytest.mark.parametrize("command", ["check", "export"])
def test_cli_refuses_a_result_with_an_unknown_key(tmp_path, capsys, command):
    from quadruped_gui.cli import main

    d = result_file()
    d["scenario"]["timing"]["dtt"] = 0.1
    p = tmp_path / "r.result.json"
    p.write_text(json.dumps(d))
    args = [command, str(p)] + (["--csv", str(tmp_path / "o.csv")] if command == "export" else [])
    assert main(args) == 2
    assert "scenario.timing.dtt: unknown key (did you mean scenario.timing.dt?)" in capsys.readouterr().err


def test_cli_refuses_a_study_with_an_unknown_key(tmp_path, capsys):
    from quadruped_gui.cli import main

    p = tmp_path / "s.json"
    p.write_text(json.dumps({"format": "quadruped-gui/study@1", "base": walk(), "vary": {"model.mass": [1]},
                             "timeuot": 3}))
    assert main(["sweep", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    assert "timeuot: unknown key (did you mean timeout?)" in capsys.readouterr().err



def test_a_result_with_every_optional_part_written_by_the_program_loads(tmp_path):
    """Accurate transcription (mid), stopped early (failure), options, multipliers, binding."""
    from builders import make_scenario
    from quadruped_gui.files.results import save_result
    from quadruped_gui.trajopt import SolveOptions, solve

    scn = make_scenario(total_time=0.5, cycle_period=0.5, presets=["trot"], goal=(1.1, 1.0, 0.42))
    options = SolveOptions(transcription="accurate", max_iter=2)
    r = solve(scn, options)
    assert r.status == "max_iter" and r.failure and r.mid is not None and r.multipliers
    path = tmp_path / "r.result.json"
    save_result(path, scn, r, options)
    written = json.loads(path.read_text())
    assert {"mid", "failure", "options", "multipliers", "ipopt_binding"} <= set(written)
    d = load_result(path)
    assert json.loads(json.dumps(file_dict(d))) == written
    worker_style = {**written, "warm_start": False}  # the window's solves add this
    validate_result(worker_style)
