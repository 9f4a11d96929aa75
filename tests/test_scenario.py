import json

import numpy as np
import pytest

from builders import EXAMPLES
from quadruped_gui.errors import InputError
from quadruped_gui.files.scenario import load_scenario, save_scenario, scenario_from_dict

GOOD = {"format": "quadruped-gui/scenario@1", "name": "jump",
        "model": {"mass": 30.42, "gravity": 9.81,
                  "inertia": {"xx": 0.88, "yy": 1.85, "zz": 1.97, "xy": 0.0, "xz": 0.0, "yz": 0.0},
                  "body_size": [1.02, 0.57, 0.168],
                  "feet": {"lf_xy": [0.34, 0.19], "leg_height": 0.336, "lf_to_lh": 0.68, "lf_to_rf": 0.38},
                  "friction": 1.0},
        "timing": {"total_time": 2.0, "cycle_period": 1.0, "gait_period": 0.25, "dt": 0.05},
        "initial": {"position": [1, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
        "final": {"position": [3, 2.5, 0.42], "euler_zyx_deg": [45, 0, 0]},
        "gait": ["CCSCCCSC"] * 4}


def modified(path, value):
    d = json.loads(json.dumps(GOOD))
    node = d
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


def test_good_file_and_defaults():
    s = scenario_from_dict(GOOD)
    assert s.model.mass == 30.42 and s.timing.n_slots == 8
    assert s.grid.cells[:, 2].sum() == 0
    d = modified(["model"], KeyError)
    assert scenario_from_dict(d).model.mass == pytest.approx(30.4213964625)
    np.testing.assert_allclose(scenario_from_dict(d).model.nominal_feet[:, 2], -0.42)


@pytest.mark.parametrize("path, value, words", [
    (["format"], "other@2", "format"),
    (["model", "mass"], "30", "model.mass: expected a number"),
    (["model", "mass"], -3, "model.mass: must be positive"),
    (["model", "body_size", 1], 0, r"model.body_size\[1\]: must be positive"),
    (["model", "friction"], -1, "model.friction: must be positive"),
    (["model", "inertia", "xy"], 5.0, "positive definite"),
    (["model", "inertia", "yz"], KeyError, "model.inertia.yz: missing"),
    (["model", "body_size"], [1, 2], "model.body_size: expected a list of 3 numbers"),
    (["model", "feet", "leg_height"], None, "model.feet.leg_height"),
    (["timing", "dt"], 0.3, "timing.dt: must be between"),
    (["timing", "gait_period"], 0.3, "timing.gait_period: cycle period 1 s is not a whole number"),
    (["timing"], KeyError, "timing: missing"),
    (["timing", "total_time"], KeyError, "timing.total_time: missing"),
    (["initial", "position"], [1, 1], "initial.position"),
    (["final", "position"], [1, 1, -0.1], "above the ground"),
    (["final", "euler_zyx_deg"], [0, "a", 0], "final.euler_zyx_deg"),
    (["gait"], ["CCC"] * 4, "gait: row LF has 3 slots"),
    (["gait"], "CCCC", "4 strings"),
    (["gait"], KeyError, "gait: missing"),
])
def test_bad_files_name_the_key(path, value, words):
    with pytest.raises(InputError, match=words):
        scenario_from_dict(modified(path, value))


def test_presets_key():
    d = modified(["gait"], KeyError)
    d["presets"] = ["jump", "trot"]
    s = scenario_from_dict(d)
    assert s.grid.to_strings()[0] == "CCSCCCSS"
    d["presets"] = ["jump", "gallop"]
    with pytest.raises(InputError, match="gallop"):
        scenario_from_dict(d)


def test_malformed_json_file(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"format": "quadruped-gui/scenario@1", ')
    with pytest.raises(InputError, match="not valid JSON"):
        load_scenario(p)
    with pytest.raises(InputError, match="no such"):
        load_scenario(tmp_path / "missing.json")


def test_every_example_loads_and_round_trips(tmp_path):
    names = sorted(p.stem for p in EXAMPLES.glob("*.json"))
    assert names == ["anymal_c_trot", "b2_trot", "gap", "go2_payload_jump", "go2_trot", "go2_trot_run", "jump", "kerb",
                     "pace", "ramp", "run", "spot_trot", "stairs", "trot_run", "walk"]
    for name in names:
        s = load_scenario(EXAMPLES / f"{name}.json")
        out = tmp_path / f"{name}.json"
        save_scenario(out, s)
        s2 = load_scenario(out)
        assert s2.to_dict() == s.to_dict()
        # every example ends with feet in contact (a motion cannot stop out of a flight)
        assert s.grid.knot_contacts()[-1].any(), name
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_atomic_save_keeps_old_file_on_failure(tmp_path, monkeypatch):
    s = scenario_from_dict(GOOD)
    p = tmp_path / "s.json"
    save_scenario(p, s)
    before = p.read_text()
    import quadruped_gui.files.scenario as mod

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(mod.os, "replace", boom)
    with pytest.raises(OSError):
        save_scenario(p, s)
    assert p.read_text() == before
    assert not list(tmp_path.glob(".*.tmp"))


def test_optional_solver_settings():
    d = json.loads(json.dumps(GOOD))
    d["solver"] = {"hessian": "limited-memory", "max_iter": 80}
    s = scenario_from_dict(d)
    assert s.extra["solver"] == {"hessian": "limited-memory", "max_iter": 80}
    assert s.to_dict()["solver"] == {"hessian": "limited-memory", "max_iter": 80}
    d["solver"] = {"transcription": "accurate"}
    assert scenario_from_dict(d).extra["solver"] == {"transcription": "accurate"}
    for bad, words in (({"hessian": "bfgs"}, "solver.hessian"), ({"max_iter": -1}, "solver.max_iter"),
                       ({"max_iter": 2.5}, "solver.max_iter"), ("fast", "solver: expected an object"),
                       ({"transcription": "rk4"}, "solver.transcription: expected one of euler, accurate")):
        d["solver"] = bad
        with pytest.raises(InputError, match=words):
            scenario_from_dict(d)
