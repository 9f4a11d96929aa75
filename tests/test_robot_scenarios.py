"""A scenario that names a real robot (``"model": {"robot": …}``): model/robot_model.py, the
scenario and result files, the ``robots`` command, and a study that varies the robot."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from builders import ROOT, make_scenario
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import load_result, result_to_dict, save_result, validate_result
from quadruped_gui.files.scenario import load_scenario, save_scenario, scenario_from_dict
from quadruped_gui.model import kinematics
from quadruped_gui.model.library_command import model_object
from quadruped_gui.model.robot import LIBRARY, library_ids, library_robot
from quadruped_gui.model.robot_model import (BOX_SHAPE, JOINT_MARGIN, KNEE_MARGIN, MIDLINE_GAP, leg_box,
                                             model_from_object, robot_ids)
from quadruped_gui.srbd import LEGS, Model
from quadruped_gui.studies.study import study_from_dict
from quadruped_gui.verify.check import check_result

GO2_H = library_robot("unitree_go2").stand_height


def go2_scenario(model=None, **kw):
    """A 1 s Go2 trot of 15 cm at its stand height."""
    m = {"robot": "unitree_go2"} if model is None else model
    return make_scenario(start=(1.0, 1.0, GO2_H), goal=(1.15, 1.0, GO2_H), model=m, **kw)


def scenario_dict(model, start_z=GO2_H):
    return {"format": "quadruped-gui/scenario@1", "name": "t",
            "timing": {"total_time": 1.0, "cycle_period": 0.5, "gait_period": 0.25, "dt": 0.05},
            "initial": {"position": [1.0, 1.0, start_z], "euler_zyx_deg": [0, 0, 0]},
            "final": {"position": [1.15, 1.0, start_z], "euler_zyx_deg": [0, 0, 0]},
            "presets": ["trot", "trot"], "model": model}


# --- the model a robot gives ---------------------------------------------------------------

def test_a_named_robot_gives_its_mass_inertia_feet_and_hips():
    r = library_robot("unitree_go2")
    m = go2_scenario().model
    assert m.mass == r.mass and np.array_equal(m.inertia, r.inertia_matrix)
    assert m.stand_height == pytest.approx(r.stand_height)
    for i, leg in enumerate(LEGS):
        g = r.leg(leg)
        assert m.nominal_feet[i] == pytest.approx([g.foot[0], g.foot[1], -r.stand_height])
        assert m.hips[i] == pytest.approx(g.hip)
        assert np.all(m.foot_lower[i] < m.nominal_feet[i]) and np.all(m.nominal_feet[i] < m.foot_upper[i])


def test_the_seed_stays_the_default_and_can_be_named():
    assert make_scenario().model == Model()
    assert model_from_object({"robot": "seed"}) == Model()
    assert model_from_object({"robot": "seed", "stand_height": 0.50}).stand_height == pytest.approx(0.50)
    assert "robot" not in make_scenario().to_dict()["model"]


@pytest.mark.parametrize("robot_id", library_ids())
def test_each_kinematic_box_follows_the_rule(robot_id):
    """Every point of the box (the rule's grid and a finer one) is reachable by the leg's
    inverse kinematics inside the margins; the box is the rule's shape and stays off the
    body's mid-plane; a box 10 % larger (when the scale is below 1) is not reachable."""
    r = library_robot(robot_id)
    for leg in LEGS:
        g = r.leg(leg)
        lo, hi = leg_box(r, leg)
        nominal = np.array([g.foot[0], g.foot[1], -r.stand_height])
        half = (hi - lo) / 2
        assert np.all(lo < nominal) and np.all(nominal < hi)
        full = np.array(BOX_SHAPE) * (g.thigh + g.shank)
        s = half[0] / full[0]
        assert 0 < s <= 1 + 1e-12
        assert half[2] == pytest.approx(s * full[2])  # z is never clipped
        assert min(abs(lo[1]), abs(hi[1])) >= MIDLINE_GAP - 1e-12 and lo[1] * hi[1] > 0

        def reachable(a, b, n=7):
            axes = [np.linspace(a[j], b[j], n) for j in range(3)]
            pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
            centre = pts + np.array([0, 0, g.foot_radius]) - np.array(g.hip)
            ik = kinematics.inverse_kinematics(g, centre)
            q = ik.q
            return bool(np.all(ik.reachable) and np.all(q >= g.lower + JOINT_MARGIN - 1e-6)
                        and np.all(q <= g.upper - JOINT_MARGIN + 1e-6)
                        and np.all(np.abs(q[:, 2]) >= KNEE_MARGIN - 1e-6))

        assert reachable(lo, hi, 5)
        if s < 0.99:
            big = nominal + 1.1 * (np.array([half[0], half[0] * full[1] / full[0], half[2]]))
            small = nominal - 1.1 * (np.array([half[0], half[0] * full[1] / full[0], half[2]]))
            assert not reachable(small, big, 5), f"{robot_id} {leg}: the box could be larger"


# --- overrides and errors -------------------------------------------------------------------

def test_overrides_change_only_what_they_name():
    base = go2_scenario().model
    m = go2_scenario({"robot": "unitree_go2", "mass": 17.5, "inertia": {"xx": 0.2}, "friction": 0.7,
                      "legs": {"LF": {"joints": {"kfe": {"torque": 30.0}}}}}).model
    assert m.mass == 17.5 and m.friction == 0.7
    I, I0 = np.array(m.inertia), np.array(base.inertia)
    assert I[0, 0] == 0.2 and I[1, 1] == I0[1, 1] and I[0, 1] == I0[0, 1]
    assert m.robot.leg("LF").torque_limit[2] == 30.0
    assert m.robot.leg("RF").torque_limit[2] == base.robot.leg("RF").torque_limit[2]
    assert np.array_equal(m.foot_lower, base.foot_lower)


def test_a_stand_height_override_moves_the_feet_and_rederives_the_boxes():
    m = go2_scenario({"robot": "unitree_go2", "stand_height": 0.24}).model
    assert m.stand_height == pytest.approx(0.24)
    assert np.all(m.nominal_feet[:, 2] == pytest.approx(-0.24))
    lo, hi = leg_box(m.robot, "LF")
    assert m.foot_lower[0] == pytest.approx(lo) and m.foot_upper[0] == pytest.approx(hi)


def test_a_box_override_replaces_one_legs_box():
    base = go2_scenario().model
    lo, hi = base.foot_lower[0].copy(), base.foot_upper[0].copy()
    lo[0] -= 0.01
    m = go2_scenario({"robot": "unitree_go2", "boxes": {"LF": {"lower": lo.tolist(), "upper": hi.tolist()}}}).model
    assert m.foot_lower[0] == pytest.approx(lo)
    assert np.array_equal(m.foot_lower[1:], base.foot_lower[1:])
    d = scenario_from_dict(scenario_dict({"robot": "unitree_go2", "boxes": {"LF": {"lower": lo.tolist(),
                                                                                   "upper": hi.tolist()}}}))
    assert d.to_dict()["model"]["boxes"] == {"LF": {"lower": lo.tolist(), "upper": hi.tolist()}}


@pytest.mark.parametrize("model, message", [
    ({"robot": "unitre_go2"}, "model.robot: unknown robot 'unitre_go2' (did you mean unitree_go2?"),
    ({"robot": 3}, "model.robot: expected a library robot's id or a robot file's path"),
    ({"robot": "unitree_go2", "feet": {"leg_height": 0.3}}, "model.feet: the seed robot's shape"),
    ({"robot": "unitree_go2", "body_size": [1, 1, 1]}, "model.body_size: the seed robot's shape"),
    ({"legs": {"LF": {"thigh": 0.3}}}, "model.legs: only for a robot with legs"),
    ({"robot": "seed", "legs": {}}, "model.legs: only for a robot with legs"),
    ({"robot": "unitree_go2", "masss": 3}, "model.masss: unknown key (did you mean model.mass?)"),
    ({"robot": "unitree_go2", "legs": {"LF": {"thihg": 0.3}}}, "model.legs.LF.thihg: unknown key"),
    ({"robot": "unitree_go2", "legs": {"LF": {"thigh": -0.3}}}, "model.legs.LF.thigh: must be positive"),
    ({"robot": "unitree_go2", "inertia": {"xx": -1}}, "model.inertia"),
    ({"robot": "unitree_go2", "boxes": {"LF": {"lower": [0, 0, 0], "upper": [0.1, 0.1, 0.1]}}},
     "model.boxes.LF"),
    ({"robot": "robots/none.json"}, "model.robot: no robot file 'robots/none.json'"),
])
def test_bad_robot_models_name_the_key(model, message):
    with pytest.raises(InputError) as e:
        scenario_from_dict(scenario_dict(model))
    assert message in str(e.value)


def test_robot_ids_list_the_seed_first_then_the_library():
    assert robot_ids() == ("seed",) + tuple(library_ids())


# --- files ----------------------------------------------------------------------------------

def _robot_file(folder, mass=14.0):
    d = json.loads((LIBRARY / "unitree_go2.json").read_text())
    d["id"], d["name"], d["mass"] = "mine", "my dog", mass
    (folder / "robots").mkdir(exist_ok=True)
    (folder / "robots" / "mine.json").write_text(json.dumps(d))


def test_a_robot_file_is_relative_to_the_scenario_folder_and_a_save_elsewhere_keeps_it(tmp_path):
    _robot_file(tmp_path)
    (tmp_path / "a.json").write_text(json.dumps(scenario_dict({"robot": "robots/mine.json", "mass": 15.0})))
    s = load_scenario(tmp_path / "a.json")
    assert s.model.mass == 15.0 and s.model.robot.name == "my dog"
    assert s.to_dict()["model"] == {"robot": "robots/mine.json", "mass": 15.0, "gravity": 9.81, "friction": 1.0}
    assert s.to_dict(portable=True)["model"]["robot"] == str((tmp_path / "robots" / "mine.json").resolve())
    (tmp_path / "sub").mkdir()
    save_scenario(tmp_path / "sub" / "b.json", s)
    assert json.loads((tmp_path / "sub" / "b.json").read_text())["model"]["robot"] == "../robots/mine.json"
    again = load_scenario(tmp_path / "sub" / "b.json")
    assert again.model == s.model
    # a scenario read without its folder does not find the file
    with pytest.raises(InputError, match="no robot file 'robots/mine.json'"):
        scenario_from_dict(scenario_dict({"robot": "robots/mine.json"}))


def test_the_scenario_round_trips_its_reference_and_overrides():
    s = go2_scenario({"robot": "unitree_go2", "mass": 16.0, "inertia": {"yz": 0.001}, "stand_height": 0.25})
    d = s.to_dict()
    assert d["model"] == {"robot": "unitree_go2", "mass": 16.0, "inertia": {"yz": 0.001}, "stand_height": 0.25,
                          "gravity": 9.81, "friction": 1.0}
    assert scenario_from_dict(d).model == s.model


@pytest.fixture(scope="module")
def go2_result():
    from quadruped_gui.trajopt import solve
    scn = go2_scenario({"robot": "unitree_go2", "mass": 16.0})
    r = solve(scn)
    assert r.status == "optimal", r.message
    return json.loads(json.dumps(result_to_dict(scn, r)))


def test_a_robot_plan_solves_and_passes_check(go2_result):
    rep = check_result(validate_result(json.loads(json.dumps(go2_result))))
    assert rep.passed, rep.text if hasattr(rep, "text") else rep


def test_the_result_holds_the_resolved_robot(go2_result):
    m = go2_result["model"]
    r = library_robot("unitree_go2")
    assert m["robot"] == "unitree_go2" and m["robot_id"] == "unitree_go2" and m["mass"] == 16.0
    assert m["stand_height"] == pytest.approx(r.stand_height)
    assert m["legs"]["LF"]["thigh"] == r.leg("LF").thigh
    assert go2_result["scenario"]["model"]["mass"] == 16.0  # the file keeps the override


def test_a_result_stands_alone_when_its_robot_file_is_gone(tmp_path):
    from quadruped_gui.trajopt import solve
    _robot_file(tmp_path, mass=14.0)
    (tmp_path / "a.json").write_text(json.dumps(scenario_dict({"robot": "robots/mine.json"})))
    scn = load_scenario(tmp_path / "a.json")
    r = solve(scn)
    assert r.status == "optimal"
    save_result(tmp_path / "a_result.json", scn, r)
    shutil.rmtree(tmp_path / "robots")
    loaded = load_result(tmp_path / "a_result.json")
    assert loaded["scenario_obj"].model.mass == 14.0
    assert loaded["scenario_obj"].model.robot.name == "my dog"
    assert np.array_equal(loaded["scenario_obj"].model.foot_lower, scn.model.foot_lower)
    assert check_result(loaded).passed
    # and it opens in the window's document with the result's own numbers
    from quadruped_gui.gui.document import Document
    doc = Document()
    doc.open_result(loaded, str(tmp_path / "a_result.json"))
    assert doc.model.mass == 14.0 and doc.plan_current


def test_a_library_robot_edited_since_keeps_the_results_numbers(go2_result):
    d = json.loads(json.dumps(go2_result))
    d["model"]["legs"]["LF"]["thigh"] = 0.25  # as if the library's file had changed since
    loaded = validate_result(d)
    assert loaded["scenario_obj"].model.robot.leg("LF").thigh == 0.25


# --- the robots command ---------------------------------------------------------------------

@pytest.mark.parametrize("robot_id", library_ids())
def test_robots_json_pasted_into_a_scenario_gives_the_named_robot(robot_id):
    obj = model_object(robot_id)
    assert set(obj) >= {"robot", "mass", "inertia", "stand_height", "legs"}
    assert set(obj["inertia"]) == {"xx", "yy", "zz", "xy", "xz", "yz"}
    pasted = model_from_object(json.loads(json.dumps(obj)))
    named = model_from_object({"robot": robot_id})
    assert pasted == named


def test_robots_json_of_the_seed_gives_the_seed():
    obj = model_object("seed")
    assert obj["stand_height"] == pytest.approx(0.42) and "legs" not in obj
    assert model_from_object(json.loads(json.dumps(obj))) == Model()


def test_the_robots_command_lists_and_prints():
    run = lambda *a: subprocess.run([sys.executable, "-m", "quadruped_gui", "robots", *a], capture_output=True,
                                    text=True, cwd=ROOT)
    out = run()
    assert out.returncode == 0
    for rid in robot_ids():
        assert f"\n{rid} " in "\n" + out.stdout
    js = run("unitree_go2", "--json")
    assert js.returncode == 0 and json.loads(js.stdout)["robot"] == "unitree_go2"
    bad = run("unitre_go2")
    assert bad.returncode == 2 and "did you mean unitree_go2?" in bad.stderr and "Traceback" not in bad.stderr


# --- studies --------------------------------------------------------------------------------

def test_a_study_varies_the_robot_at_each_robots_height(tmp_path):
    _robot_file(tmp_path)
    base = scenario_dict({"robot": "unitree_go2", "mass": 20.0})
    study = study_from_dict({"format": "quadruped-gui/study@1", "name": "robots", "base": base,
                             "vary": {"model.robot": ["seed", "anymal_c", "robots/mine.json"]}}, tmp_path)
    cands = study.candidates()
    assert all(c.valid for c in cands), [c.error for c in cands]
    heights = [scenario_from_dict(c.scenario).initial.position[2] for c in cands]
    assert heights == pytest.approx([0.42, library_robot("anymal_c").stand_height, GO2_H])
    masses = [scenario_from_dict(c.scenario).model.mass for c in cands]
    assert masses == pytest.approx([Model().mass, library_robot("anymal_c").mass, 14.0])  # the base's 20 kg is Go2's
    assert scenario_from_dict(cands[1].scenario).final.position[2] == pytest.approx(
        library_robot("anymal_c").stand_height)


def test_a_study_that_varies_the_height_too_keeps_it():
    base = scenario_dict({"robot": "unitree_go2"})
    study = study_from_dict({"format": "quadruped-gui/study@1", "name": "r", "base": base,
                             "vary": {"model.robot": ["anymal_c"], "initial.position.2": [0.45]}})
    (c,) = study.candidates()
    assert c.scenario["initial"]["position"][2] == 0.45
    assert c.scenario["final"]["position"][2] == pytest.approx(library_robot("anymal_c").stand_height)
