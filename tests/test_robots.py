"""model/robot.py: the robot description, its JSON file, and the library shipped with the package."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from quadruped_gui.errors import InputError
from quadruped_gui.model.kinematics import foot_position, inverse_kinematics
from quadruped_gui.model.robot import (LIBRARY, leg_name, library_ids, library_robot, load_robot,
                                       robot_from_dict, robot_json, robot_to_dict)

REQUIRED = {"unitree_go1", "unitree_go2", "unitree_a1", "unitree_aliengo", "unitree_b2", "anymal_c", "spot"}

# The issue's table (issue 21): mass kg, Ixx/Iyy/Izz kg·m², CoM height m, LF hip m, thigh/shank m.
TABLE = {
    "unitree_go1": (12.74, (0.127, 0.394, 0.423), 0.269, (0.190, 0.046, 0.019), (0.213, 0.213)),
    "unitree_go2": (15.21, (0.170, 0.484, 0.535), 0.267, (0.196, 0.046, 0.021), (0.213, 0.213)),
    "anymal_c": (44.97, (2.012, 3.834, 3.970), 0.506, (0.299, 0.104, 0.053), (0.285, 0.328)),
    "spot": (50.34, (0.661, 2.058, 2.189), 0.443, (0.316, 0.055, 0.020), (0.321, 0.336)),
}


def raw(robot_id: str) -> dict:
    return json.loads((LIBRARY / f"{robot_id}.json").read_text())


def test_the_library_holds_the_required_robots():
    assert REQUIRED <= set(library_ids())


@pytest.mark.parametrize("robot_id", sorted(TABLE))
def test_the_issues_table_matches_the_json_within_rounding(robot_id):
    d = raw(robot_id)
    mass, inertia, height, hip, lengths = TABLE[robot_id]
    half = 0.0005 + 1e-12  # the table's last digit, rounded either way (0.0465 shows as 0.046)
    assert d["mass"] == pytest.approx(mass, abs=10 * half)
    assert [d["inertia"][k] for k in ("xx", "yy", "zz")] == pytest.approx(inertia, abs=half)
    assert d["stand_height"] == pytest.approx(height, abs=half)
    lf = d["legs"]["LF"]
    assert lf["hip"] == pytest.approx(hip, abs=half)
    assert [lf["thigh"], lf["shank"]] == pytest.approx(lengths, abs=half)


@pytest.mark.parametrize("robot_id", library_ids())
def test_every_entry_is_a_valid_robot(robot_id):
    r = library_robot(robot_id)
    assert r.id == robot_id
    assert np.linalg.eigvalsh(r.inertia_matrix).min() > 0
    I = np.linalg.eigvalsh(r.inertia_matrix)
    assert I[0] + I[1] >= I[2]  # a physical inertia: the triangle inequality of its principal moments
    assert r.source["file"] and r.source["licence"] and r.source["pose"]["joints"]
    for leg in r.legs:
        assert (leg.lower < leg.upper).all() and (leg.torque_limit > 0).all()
        assert leg.side * leg.hip[1] > 0 and leg.side * leg.foot[1] > 0
        # the nominal foot is reachable within the joint ranges, away from singular poses
        ik = inverse_kinematics(leg, leg.nominal_foot_from_hip)
        assert ik.reachable and ik.in_range and ik.singular == ""
        np.testing.assert_allclose(foot_position(leg, ik.q), leg.nominal_foot_from_hip, atol=1e-12)
        # standing: the feet on the ground, stand_height below the CoM
        assert leg.foot[2] == pytest.approx(-r.stand_height, abs=0.005)


@pytest.mark.parametrize("robot_id", library_ids())
def test_the_standing_pose_recorded_is_the_nominal_feet(robot_id):
    """The maker's joint values of the recorded pose, mapped by each joint's sign and offset,
    put our legs' feet where the entry's nominal feet are (to the model file's own precision:
    ANYmal C's joint axes, from 6-digit quaternions, are off the base axes by ~1e-7)."""
    r = library_robot(robot_id)
    joints = r.source["pose"]["joints"]
    for leg in r.legs:
        q = np.array([j.sign * joints[j.maker_name] + j.offset for j in leg.joints])
        np.testing.assert_allclose(foot_position(leg, q), leg.nominal_foot_from_hip, atol=1e-6)


@pytest.mark.parametrize("robot_id", library_ids())
def test_a_library_file_round_trips_exactly(robot_id):
    r = library_robot(robot_id)
    assert robot_from_dict(robot_to_dict(r)) == r
    assert robot_json(r) == (LIBRARY / f"{robot_id}.json").read_text()


def test_spot_records_the_makers_mass_beside_the_models():
    r = library_robot("spot")
    assert r.mass == pytest.approx(50.34, abs=0.005)
    assert r.source["maker_mass"] == 32.5 and "32.5" in r.source["notes"]


def test_anymal_knees_face_each_other_and_unitree_knees_bend_backward():
    knees = {g.name: g.knee for g in library_robot("anymal_c").legs}
    assert knees == {"LF": "backward", "RF": "backward", "LH": "forward", "RH": "forward"}
    assert {g.knee for g in library_robot("unitree_go2").legs} == {"backward"}


def test_makers_leg_names():
    assert [leg_name(n) for n in ("FL", "FR", "RL", "RR")] == ["LF", "RF", "LH", "RH"]
    assert [leg_name(n) for n in ("LF", "LH", "RF", "RH")] == ["LF", "LH", "RF", "RH"]
    assert library_robot("unitree_go2").leg("RL").name == "LH"
    with pytest.raises(InputError, match="unknown leg name 'XX'"):
        leg_name("XX")


def test_an_unknown_robot_names_the_nearest():
    with pytest.raises(InputError, match=r"unknown robot 'unitree_go3' \(did you mean unitree_go1\?\)|unitree_go2"):
        library_robot("unitree_go3")


def broken(change, robot_id="unitree_go2"):
    d = copy.deepcopy(raw(robot_id))
    change(d)
    return d


@pytest.mark.parametrize("change, message", [
    (lambda d: d["legs"]["LF"].update(thihg=0.2), r"^legs\.LF\.thihg: unknown key \(did you mean legs\.LF\.thigh\?\)$"),
    (lambda d: d.update(stand_hieght=0.3), r"^stand_hieght: unknown key \(did you mean stand_height\?\)$"),
    (lambda d: d["inertia"].update(x_y=0.0), r"^inertia\.x_y: unknown key \(did you mean inertia\.xy\?\)$"),
    (lambda d: d["legs"]["LF"]["joints"]["kfe"].update(torqe=1), r"^legs\.LF\.joints\.kfe\.torqe: unknown key"),
    (lambda d: d["legs"]["LF"].update(thigh=-0.2), r"^legs\.LF\.thigh: must be positive, got -0\.2$"),
    (lambda d: d["legs"]["RH"].update(knee="sideways"), r"^legs\.RH\.knee: expected one of backward, forward"),
    (lambda d: d["legs"]["LH"].update(hip=[0, 1]), r"^legs\.LH\.hip: expected a list of 3 numbers"),
    (lambda d: d["legs"]["LH"].update(hip=[0, "a", 1]), r"^legs\.LH\.hip\[1\]: expected a number"),
    (lambda d: d["legs"].pop("RF"), r"^legs\.RF: missing"),
    (lambda d: d["legs"]["LF"]["joints"]["hfe"].update(lower=5.0), r"^legs\.LF\.joints\.hfe\.upper: must be above"),
    (lambda d: d["legs"]["LF"]["joints"]["haa"].update(torque=0), r"^legs\.LF\.joints\.haa\.torque: must be positive"),
    (lambda d: d["legs"]["LF"]["joints"]["haa"].update(sign=2), r"^legs\.LF\.joints\.haa\.sign: must be 1 or -1"),
    (lambda d: d["inertia"].update(xy=1.0), r"^inertia: must be positive definite"),
    (lambda d: d.update(mass=True), r"^mass: expected a number, got True$"),
    (lambda d: d.pop("stand_height"), r"^stand_height: missing$"),
    (lambda d: d["source"].update(licnce="x"), r"^source\.licnce: unknown key \(did you mean source\.licence\?\)$"),
])
def test_bad_robot_files_name_the_key_path(change, message):
    with pytest.raises(InputError, match=message):
        robot_from_dict(broken(change))


def test_a_prefix_names_where_the_robot_sits():
    with pytest.raises(InputError, match=r"^model\.legs\.LF\.thigh: must be positive"):
        robot_from_dict(broken(lambda d: d["legs"]["LF"].update(thigh=0)), path="model.")


def test_load_robot_names_the_file(tmp_path):
    path = tmp_path / "mine.json"
    path.write_text("{ not json")
    with pytest.raises(InputError, match=r"mine\.json: not JSON \(line 1"):
        load_robot(path)
    path.write_text(json.dumps(broken(lambda d: d["legs"]["LF"].update(shank="long"))))
    with pytest.raises(InputError, match=r"mine\.json: legs\.LF\.shank: expected a number, got 'long'"):
        load_robot(path)
    with pytest.raises(InputError, match="cannot read"):
        load_robot(tmp_path / "missing.json")
    path.write_text(robot_json(library_robot("anymal_c")))
    assert load_robot(path) == library_robot("anymal_c")


def test_a_missing_speed_limit_is_null_and_kept():
    d = raw("unitree_go1")
    assert d["legs"]["LF"]["joints"]["kfe"]["speed"] is None
    assert np.isnan(library_robot("unitree_go1").leg("LF").speed_limit).all()
    d["legs"]["LF"]["joints"]["kfe"]["speed"] = 30.1
    r = robot_from_dict(d)
    assert r.leg("LF").joints[2].speed == 30.1
    assert robot_to_dict(r) == d
