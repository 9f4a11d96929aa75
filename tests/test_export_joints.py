"""The CSV's joint angle and torque columns for a model with legs (outputs/joints.py, outputs/export.py)."""
import json

import numpy as np

from plans import solved_robot_result, stepped_plan
from quadruped_gui.cli import main
from quadruped_gui.files.results import validate_result
from quadruped_gui.outputs import export, joints
from quadruped_gui.verify.robot_limits import robot_limits

JOINT_COLUMNS = ([f"q_{leg}_{j}" for leg in ("LF", "LH", "RF", "RH") for j in ("haa", "hfe", "kfe")]
                 + [f"tau_{leg}_{j}" for leg in ("LF", "LH", "RF", "RH") for j in ("haa", "hfe", "kfe")])


def test_a_robot_with_legs_adds_joint_angle_and_torque_columns_after_the_others():
    header, rows = export.csv_table(validate_result(solved_robot_result()), rate=20)
    assert header == list(export.CSV_COLUMNS) + JOINT_COLUMNS
    assert header[45:48] == ["q_LF_haa", "q_LF_hfe", "q_LF_kfe"] and header[-1] == "tau_RH_kfe"
    assert rows.shape == (21, 69)


def test_the_seed_robot_has_no_joint_columns():
    header, rows = export.csv_table(stepped_plan(), rate=20)
    assert header == list(export.CSV_COLUMNS) and rows.shape[1] == 45


def test_knot_rows_hold_the_checks_joint_angles_and_torques():
    d = validate_result(solved_robot_result())
    header, rows = export.csv_table(d, rate=20)  # dt 0.05: every row is a knot
    lim = robot_limits(d)
    q = rows[:, 45:57].reshape(-1, 4, 3)
    tau = rows[:, 57:69].reshape(-1, 4, 3)
    np.testing.assert_allclose(q, lim.q, atol=1e-9)  # the check's own inverse kinematics agrees
    np.testing.assert_allclose(tau[:-1], lim.tau[:-1], atol=1e-9)  # the final row holds the last step's force
    stance = rows[:-1, 41:45].astype(bool)
    assert np.all(np.abs(tau[:-1][~stance]) < 1e-12)  # a swing foot carries no force, so no torque
    assert np.abs(tau[:-1][stance]).max() > 1.0
    assert np.abs(q[0] - [0.0, 0.9, -1.79]).max() < 0.02  # the Go2's standing pose (its home keyframe)


def test_between_knots_the_joints_follow_the_sampled_feet():
    d = validate_result(solved_robot_result())
    header, rows = export.csv_table(d, rate=97)
    robot = joints.robot_of(d)
    col = {name: i for i, name in enumerate(header)}
    k = 37
    feet = np.array([[rows[k, col[f"{leg}_{c}"]] for c in "xyz"] for leg in ("LF", "LH", "RF", "RH")])
    j = joints.plan_joints(robot, rows[k:k + 1, 1:4], rows[k:k + 1, 7:11], feet[None], None)
    np.testing.assert_allclose(rows[k, 45:57], j.q[0].ravel(), atol=1e-12)


def test_cli_export_writes_the_joint_columns(tmp_path, capsys):
    path = tmp_path / "go2.result.json"
    path.write_text(json.dumps(solved_robot_result()))
    out = tmp_path / "go2.csv"
    assert main(["export", str(path), "--csv", str(out), "--rate", "10"]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].split(",")[-24:] == JOINT_COLUMNS
    row = lines[1].split(",")
    assert row[41:45] == ["1", "0", "0", "1"]  # contacts stay 0/1 with columns after them
    float(row[-1])
