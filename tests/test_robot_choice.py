"""Choosing a robot and overriding its numbers (model/robot_choice.py), the document's
robot edits (undo, the stand heights, robot files relative to the scenario) and the 3D
scene's legs (hip → knee → foot by the legs' inverse kinematics)."""

import json
from pathlib import Path

import numpy as np
import pytest

from quadruped_gui.errors import InputError
from quadruped_gui.files.scenario import Pose, load_scenario, save_scenario
from quadruped_gui.gui.document import Document
from quadruped_gui.model import kinematics
from quadruped_gui.model import robot_choice as rc
from quadruped_gui.model.robot import library_robot, robot_json
from quadruped_gui.model.robot_model import model_to_object, robot_boxes
from quadruped_gui.scene.scene3d import (LEG_COLOURS, UNREACHABLE_COLOUR, RobotPose, leg_chains, robot_scene)
from quadruped_gui.srbd import LEGS, Model, quat_to_rot


def go2(**shared) -> Model:
    return rc.model_with_robot(Model(**shared), "unitree_go2")


# The model layer ---------------------------------------------------------------------------

def test_choosing_a_robot_keeps_the_shared_fields_and_the_seed_comes_back_as_the_box():
    m = go2(friction=0.6, swing_height=0.05, gravity=9.7)
    assert m.robot.id == "unitree_go2" and rc.robot_ref(m) == "unitree_go2"
    assert (m.friction, m.swing_height, m.gravity) == (0.6, 0.05, 9.7)
    assert m.mass == pytest.approx(library_robot("unitree_go2").mass)
    assert model_to_object(m) == {"robot": "unitree_go2", "gravity": 9.7, "friction": 0.6, "swing_height": 0.05}
    seed = rc.model_with_robot(m, rc.SEED)
    assert seed == Model(friction=0.6, swing_height=0.05, gravity=9.7) and rc.robot_ref(seed) == "seed"


def test_an_override_is_kept_as_the_scenario_writes_it():
    m = rc.model_with_robot_value(go2(), "mass", 15.74)
    assert m.mass == 15.74 and m.robot.mass == 15.74
    assert model_to_object(m)["mass"] == 15.74
    m = rc.model_with_robot_value(m, "ixx", 0.2)
    assert m.inertia[0][0] == 0.2 and model_to_object(m)["inertia"] == {"xx": 0.2}
    assert np.array_equal(m.foot_lower, go2().foot_lower)  # the boxes do not depend on the mass
    assert rc.model_without_overrides(m) == go2()


def test_a_new_stand_height_moves_the_feet_and_the_boxes_by_the_rule():
    m = rc.model_with_robot_value(go2(), "stand_height", 0.30)
    assert m.stand_height == 0.30 and np.all(m.nominal_feet[:, 2] == -0.30)
    lower, upper = robot_boxes(m.robot)
    assert np.array_equal(m.foot_lower, lower) and np.array_equal(m.foot_upper, upper)
    assert not np.array_equal(m.foot_lower, go2().foot_lower)
    assert model_to_object(m)["stand_height"] == 0.30


@pytest.mark.parametrize("key,value,words", [
    ("stand_height", 0.6, "stand height: at 0.6 m the LF foot is beyond its reach"),
    ("stand_height", 0.0, "stand height: must be positive"),
    ("mass", -1.0, "mass: must be positive"),
    ("ixy", 5.0, "inertia: must be positive definite"),
])
def test_a_refused_override_names_its_field(key, value, words):
    with pytest.raises(InputError, match=words.replace("(", r"\(")):
        rc.model_with_robot_value(go2(), key, value)


def test_an_unknown_robot_is_refused_naming_model_robot():
    with pytest.raises(InputError, match="model.robot"):
        rc.model_with_robot(Model(), "unitree_go3")


def test_a_robot_file_is_named_relative_to_the_folder_it_is_rebased_on(tmp_path):
    (tmp_path / "robots").mkdir()
    f = tmp_path / "robots" / "mine.json"
    f.write_text(robot_json(library_robot("unitree_go1")))
    m = rc.model_with_robot(Model(), str(f))
    assert rc.robot_file_path(m) == f.resolve()
    (tmp_path / "scen").mkdir()
    r = rc.model_rebased(m, tmp_path / "scen")
    assert r == m and rc.robot_ref(r) == "../robots/mine.json" and rc.robot_file_path(r) == f.resolve()
    assert model_to_object(r)["robot"] == "../robots/mine.json"
    assert model_to_object(r, portable=True)["robot"] == str(f.resolve())
    assert rc.model_rebased(go2(), tmp_path) is not None and rc.robot_ref(rc.model_rebased(go2(), tmp_path)) == "unitree_go2"


def test_a_legs_description_gives_its_joints_and_its_box_with_the_rule():
    m = go2()
    d = rc.leg_lines(m, "LF")
    assert d["geometry"][0].startswith("hip (0.196, 0.046, 0.021)")
    assert [row[0] for row in d["joints"]] == ["haa", "hfe", "kfe"] and d["joints"][2][2] == "45.4"
    s = rc.box_scale(m, "LF")
    assert 0 < s <= 1 and f"s = {s:.2f}" in d["box"][1] and rc.BOX_RULE in d["box"][1]
    assert d["joints"][1][1] == "-90 … 200"
    assert rc.leg_lines(rc.model_with_robot(Model(), "anymal_c"), "LH")["joints"][1][1] == "no stop"


# The document -------------------------------------------------------------------------------

def test_choosing_a_robot_is_one_undo_step_and_the_stand_heights_another():
    doc = Document()
    seed = doc.model
    assert doc.set_robot("unitree_go2")
    assert doc.undo_label == "robot unitree_go2" and doc.model.robot.id == "unitree_go2"
    h = doc.model.stand_height
    assert doc.stand_heights() == {"initial": h, "final": h}
    assert doc.initial.position[2] == 0.42  # the poses are offered, not changed
    assert doc.set_stand_heights() and doc.undo_label == "start and goal heights"
    assert doc.initial.position[2] == doc.final.position[2] == round(h, 6)
    assert doc.initial.position[:2] == (1.0, 1.0) and doc.final.position[:2] == (2.0, 1.0)
    doc.undo()
    assert doc.initial.position[2] == 0.42 and doc.model.robot.id == "unitree_go2"
    doc.undo()
    assert doc.model == seed and doc.undo_label is None
    doc.redo()
    assert doc.model.robot.id == "unitree_go2" and doc.redo_label == "start and goal heights"
    assert not doc.set_robot("unitree_go2")  # the same robot: no step


def test_a_robot_that_cannot_be_had_changes_nothing():
    doc = Document()
    with pytest.raises(InputError, match="model.robot"):
        doc.set_robot("no/such/robot.json")
    assert doc.model == Model() and doc.undo_label is None


def test_a_robot_file_is_saved_relative_to_the_scenario_and_the_plan_stays_current(tmp_path):
    (tmp_path / "robots").mkdir()
    f = tmp_path / "robots" / "mine.json"
    f.write_text(robot_json(library_robot("unitree_go1")))
    doc = Document()
    doc.set_robot(str(f))  # an untitled scenario: the absolute path
    doc.set_stand_heights()
    doc.set_plan({"status": "optimal", "t": [0.0, 1.0], "x": np.tile(np.r_[np.zeros(6), 1.0, np.zeros(18)], (2, 1)),
                  "contact": np.ones((2, 4), bool)}, doc.portable_dict())
    assert doc.plan_current
    (tmp_path / "scen").mkdir()
    path = tmp_path / "scen" / "go1.json"
    doc.rebase_robot(path.parent)
    save_scenario(path, doc.scenario())
    doc.mark_saved(str(path))
    assert json.loads(path.read_text())["model"]["robot"] == "../robots/mine.json"
    assert doc.plan_current and not doc.modified
    doc.undo()
    doc.undo()  # back to the seed, then forward: the file is named as saved
    doc.redo()
    assert rc.robot_ref(doc.model) == "../robots/mine.json"
    again = load_scenario(path)
    assert again.model == doc.model and rc.robot_file_path(again.model) == f.resolve()


def test_the_stand_heights_stand_on_the_terrain_under_each_pose():
    from quadruped_gui.files.scenario import scenario_from_dict
    from builders import EXAMPLES

    d = json.loads((EXAMPLES / "kerb.json").read_text())
    doc = Document(scenario_from_dict(d))
    doc.set_robot("unitree_go2")
    z = doc.stand_heights()
    t = doc.terrain
    for which, pose in (("initial", doc.initial), ("final", doc.final)):
        ground = float(t.height(np.array([pose.position[0]]), np.array([pose.position[1]]))[0])
        assert z[which] == pytest.approx(ground + doc.model.stand_height)


# The 3D scene ------------------------------------------------------------------------------

def tilted_pose(model, lift=0.0):
    q = np.array([0.995, 0.03, 0.05, 0.08])
    q /= np.linalg.norm(q)
    r = RobotPose.standing(model, (1.0, 1.0, model.stand_height + 0.01), tuple(q))
    feet = np.array(r.feet)
    feet[0] += (0.03, -0.02, 0.04 + lift)  # LF off its nominal place (in swing)
    return RobotPose(r.position, r.quat, tuple(map(tuple, feet)))


@pytest.mark.parametrize("robot_id", ["unitree_go2", "anymal_c", "spot"])
def test_the_knees_are_the_kinematics_knees_of_the_plans_feet(robot_id):
    model = rc.model_with_robot(Model(), robot_id)
    pose = tilted_pose(model)
    rot = quat_to_rot(np.array(pose.quat))
    p = np.array(pose.position)
    chains = leg_chains(model, p, rot, pose.feet)
    pts, prims = robot_scene(model, [pose], True, True)
    by_key = {pr.key: pr for pr in prims}
    for i, name in enumerate(LEGS):
        leg = model.robot.leg(name)
        centre = np.array(pose.feet[i]) + (0.0, 0.0, leg.foot_radius)
        ik = kinematics.inverse_kinematics(leg, rot.T @ (centre - p) - np.array(leg.hip))
        assert ik.reachable
        knee = p + rot @ (np.array(leg.hip) + kinematics.knee_position(leg, ik.q))
        np.testing.assert_allclose(chains.knee[i], knee, atol=1e-12)
        np.testing.assert_allclose(chains.q[i], ik.q, atol=1e-12)
        # hip → hip flexion joint → knee → the plan's foot, in the leg's colour
        hip, thigh, shank = (by_key[("robot", 0, part, i)] for part in ("hip", "thigh", "shank"))
        np.testing.assert_allclose(pts[hip.idx[0]], p + rot @ np.array(leg.hip), atol=1e-12)
        assert hip.idx[1] == thigh.idx[0] and thigh.idx[1] == shank.idx[0]
        np.testing.assert_allclose(pts[thigh.idx[1]], knee, atol=1e-12)
        np.testing.assert_allclose(pts[shank.idx[1]], pose.feet[i], atol=1e-12)
        assert thigh.style["fill"] == LEG_COLOURS[name]
        # the thigh is as long as the robot's
        assert np.linalg.norm(pts[thigh.idx[1]] - pts[thigh.idx[0]]) == pytest.approx(leg.thigh)
        assert ("robot", 0, "knee", i) in by_key and ("robot", 0, "unreachable", i) not in by_key
    # each leg's knee bends its way (the knee's sign): Unitree's backward, ANYmal's hind legs forward
    for i, name in enumerate(LEGS):
        assert np.sign(chains.q[i, 2]) == model.robot.leg(name).knee_sign


def test_a_foot_out_of_reach_is_drawn_stretched_towards_it_and_marked():
    model = go2()
    pose = tilted_pose(model, lift=-0.4)  # LF far below its hip
    pts, prims = robot_scene(model, [pose], True, False)
    by_key = {pr.key: pr for pr in prims}
    shank, gap = by_key[("robot", 0, "shank", 0)], by_key[("robot", 0, "reach", 0)]
    tip, foot = pts[shank.idx[1]], np.array(pose.feet[0])
    assert gap.idx == (shank.idx[1], gap.idx[1]) and np.allclose(pts[gap.idx[1]], foot)
    leg = model.robot.leg("LF")
    knee = pts[shank.idx[0]]
    assert np.linalg.norm(tip - knee) == pytest.approx(leg.shank)  # the leg stretched, not broken
    hfe = pts[by_key[("robot", 0, "thigh", 0)].idx[0]]
    assert np.linalg.norm(tip - hfe) == pytest.approx(leg.thigh + leg.shank, rel=1e-6)  # straight
    direction = (foot - hfe) / np.linalg.norm(foot - hfe)
    assert np.dot((tip - hfe) / np.linalg.norm(tip - hfe), direction) > 0.98  # towards the foot
    assert by_key[("robot", 0, "unreachable", 0)].label == "robot LF foot out of the leg's reach"
    assert by_key[("robot", 0, "unreachable", 0, 0)].style["fill"] == UNREACHABLE_COLOUR
    assert all(("robot", 0, "unreachable", i) not in by_key for i in (1, 2, 3))


def test_the_seed_keeps_its_legs_from_the_hips_to_the_feet():
    model = Model()
    pose = RobotPose.standing(model, (1.0, 1.0, 0.42), (1.0, 0.0, 0.0, 0.0))
    _, prims = robot_scene(model, [pose], True, True)
    kinds = {pr.key[2] for pr in prims}
    assert "leg" in kinds and not kinds & {"hip", "thigh", "shank", "knee", "reach", "unreachable"}
