"""The check's robot limits (quadruped_gui/verify/robot_limits.py): its own inverse kinematics and
joint torques, compared by hand and with model/kinematics.py, and the section ``check`` prints."""
import copy
import json
import math

import numpy as np
import pytest

from plans import raw, solved_result, solved_robot_result
from quadruped_gui.cli import main
from quadruped_gui.files.results import validate_result
from quadruped_gui.model import kinematics
from quadruped_gui.model.robot import library_ids, library_robot, robot_to_dict
from quadruped_gui.verify import robot_limits as rl
from quadruped_gui.verify.check import check_result

L1, L2, D, R = 0.2, 0.25, 0.08, 0.02
HIPS = {"LF": (0.2, 0.05, 0.0), "LH": (-0.2, 0.05, 0.0), "RF": (0.2, -0.05, 0.0), "RH": (-0.2, -0.05, 0.0)}


def hand_leg(name):
    joint = {"lower": -1.0, "upper": 1.0, "torque": 20.0, "speed": None, "maker_name": "", "sign": 1.0, "offset": 0.0}
    return {"maker_name": name, "hip": list(HIPS[name]), "foot": [HIPS[name][0], HIPS[name][1] + rl.SIDE[name] * D, -0.47],
            "hfe_offset": [0.0, 0.0], "abduction_offset": D, "thigh": L1, "shank": L2, "knee": "backward",
            "foot_radius": R, "joints": {"haa": dict(joint), "hfe": dict(joint, lower=-1.5, upper=3.0),
                                         "kfe": dict(joint, lower=-2.7, upper=0.0, torque=40.0)}}


def hand_result(yaw_deg=0.0, force=(10.0, 0.0, 100.0)):
    """Two knots, every leg straight down under its hip (the body yawed by ``yaw_deg``),
    every foot in contact; the LF foot pushed by the world-frame ``force`` rotated with the body."""
    legs = {n: hand_leg(n) for n in rl.LEGS}
    h = L1 + L2 + R  # the CoM's height: the hips at its height, the contact points on z = 0
    a = math.radians(yaw_deg)
    rot = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    x = np.zeros((2, 25))
    x[:, 0:3] = (0.3, -0.2, h)
    x[:, 6:10] = (math.cos(a / 2), 0.0, 0.0, math.sin(a / 2))
    for i, n in enumerate(rl.LEGS):
        centre = np.array(HIPS[n]) + (0.0, rl.SIDE[n] * D, -(L1 + L2))
        x[:, 13 + 3 * i:16 + 3 * i] = x[0, 0:3] + rot @ centre - (0.0, 0.0, R)
    u = np.zeros((1, 12))
    u[0, 0:3] = rot @ np.array(force)
    return {"model": {"legs": legs, "robot_name": "hand"},
            "arrays": {"x": x, "u": u, "contact": np.ones((2, 4), bool), "t": np.array([0.0, 0.05])}}


@pytest.mark.parametrize("yaw", [0.0, 90.0, -30.0])
def test_a_straight_leg_with_a_known_force_gives_known_torques(yaw):
    rep = rl.robot_limits(hand_result(yaw, force=(10.0, 0.0, 100.0)))
    np.testing.assert_allclose(rep.q[0], 0.0, atol=1e-7)  # every leg straight down: all joints 0
    # τ = Jᵀ(−f) with the foot at (0, d, −(l1 + l2)) from the hip: haa −d·f_z, hfe (l1 + l2) f_x, kfe l2 f_x
    np.testing.assert_allclose(rep.tau[0, 0], [-D * 100.0, (L1 + L2) * 10.0, L2 * 10.0], atol=1e-6)
    np.testing.assert_allclose(rep.tau[0, 1:], 0.0, atol=1e-12)  # no force, no torque
    np.testing.assert_allclose(rep.tau[1], 0.0)  # the last knot has no force
    assert rep.torque["LF", "haa"].value == pytest.approx(8.0 / 20.0)
    assert rep.torque["LF", "kfe"].value == pytest.approx(2.5 / 40.0)
    assert rep.passed
    assert "stretched knee" in rep.singular["LF"]  # a straight leg is singular, and reported so
    assert any("near-singular: LF stretched knee at 2 knot(s)" in line for line in rep.lines())


def test_a_sideways_force_loads_the_hip_abduction():
    rep = rl.robot_limits(hand_result(0.0, force=(0.0, 20.0, 100.0)))
    # haa: −d·f_z − (l1 + l2)·f_y
    np.testing.assert_allclose(rep.tau[0, 0], [-D * 100.0 - (L1 + L2) * 20.0, 0.0, 0.0], atol=1e-6)


def test_a_right_leg_is_the_left_one_mirrored():
    d = hand_result()
    d["arrays"]["u"][0] = 0.0
    d["arrays"]["u"][0, 6:9] = (10.0, 0.0, 100.0)  # on RF
    rep = rl.robot_limits(d)
    np.testing.assert_allclose(rep.tau[0, 2], [D * 100.0, (L1 + L2) * 10.0, L2 * 10.0], atol=1e-6)


def _standing_poses(leg, n=300, seed=0):
    """Random joint angles within the ranges whose foot lies below the abduction axis."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(leg.lower, leg.upper, size=(4 * n, 3))
    w = leg.hfe_offset[1] - leg.thigh * np.cos(q[:, 1]) - leg.shank * np.cos(q[:, 1] + q[:, 2])
    q = q[(w < -0.1 * (leg.thigh + leg.shank)) & (np.sin(q[:, 2]) * leg.knee_sign > 0.05)]  # the leg's own knee branch
    return q[:n]


@pytest.mark.parametrize("robot_id", library_ids())
def test_the_checks_kinematics_agree_with_the_models(robot_id):
    robot = library_robot(robot_id)
    legs = robot_to_dict(robot)["legs"]
    for leg in robot.legs:
        g = rl.leg_geometry(leg.name, legs[leg.name])
        q = _standing_poses(leg)
        p = kinematics.foot_position(leg, q)
        pose = rl.solve_leg(g, p)
        turns = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731 (ANYmal's ranges span three turns)
        np.testing.assert_allclose(turns(pose.q - q), 0.0, atol=1e-9)  # one branch: the leg's own knee direction
        np.testing.assert_allclose(turns(pose.q - kinematics.inverse_kinematics(leg, p).q), 0.0, atol=1e-9)
        assert not pose.unreachable.any() and not pose.range_excess.any()
        np.testing.assert_allclose(rl.joint_points(g, q)[2], p, atol=1e-12)
        f = np.random.default_rng(1).normal(size=q.shape) * 100.0
        np.testing.assert_allclose(rl.leg_torques(g, q, -f), kinematics.joint_torques(leg, q, f), atol=1e-9)
        sing = kinematics.singularity(leg, q)
        mine = rl.singular_pose(g, q)
        np.testing.assert_array_equal(mine != "", sing != "")


def test_a_far_foot_is_unreachable_by_its_distance_and_a_near_one_too():
    g = rl.leg_geometry("LF", hand_leg("LF"))
    pose = rl.solve_leg(g, [[0.0, D, -(L1 + L2) - 0.03], [0.0, D, -0.01], [0.0, 0.5 * D, 0.0]])
    assert pose.unreachable[0] == pytest.approx(0.03)  # 3 cm beyond the stretched leg
    assert pose.unreachable[1] == pytest.approx(abs(L1 - L2) - 0.01)  # nearer than the folded leg
    assert pose.unreachable[2] == pytest.approx(0.5 * D + abs(L1 - L2))  # inside the abduction offset
    assert np.all(np.isfinite(pose.q))


def test_an_angle_is_taken_as_its_turn_nearest_the_range():
    q, ex = rl._into_range(np.array([[-3.0, 0.0, 0.0]]), np.array([2.0, -1.0, -1.0]), np.array([3.5, 1.0, 1.0]))
    assert q[0, 0] == pytest.approx(-3.0 + 2 * math.pi) and ex[0, 0] == 0.0
    q, ex = rl._into_range(np.array([[1.5, 0.0, 0.0]]), np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0]))
    assert q[0, 0] == 1.5 and ex[0, 0] == pytest.approx(0.5)


# --------------------------------------------------------------------------------------
# On a solved plan of the Go2.

def test_a_solved_go2_trot_is_within_the_go2s_limits_and_agrees_with_the_model():
    d = validate_result(solved_robot_result())
    rep = check_result(d)
    assert rep.passed and rep.limits is not None and rep.limits.passed, rep.limits_lines()
    robot = d["scenario_obj"].model.robot
    x, u, contact = d["arrays"]["x"], d["arrays"]["u"], d["arrays"]["contact"]
    from quadruped_gui.srbd import quat_to_rot
    for k in range(len(u)):
        rot = quat_to_rot(x[k, 6:10])
        for i, name in enumerate(rl.LEGS):
            leg = robot.leg(name)
            centre = rot.T @ (x[k, 13 + 3 * i:16 + 3 * i] + (0, 0, leg.foot_radius) - x[k, 0:3]) - np.array(leg.hip)
            ik = kinematics.inverse_kinematics(leg, centre)
            np.testing.assert_allclose(rep.limits.q[k, i], ik.q, atol=1e-9)
            tau = kinematics.joint_torques(leg, ik.q, u[k, 3 * i:3 * i + 3], rot) if contact[k, i] else np.zeros(3)
            np.testing.assert_allclose(rep.limits.tau[k, i], tau, atol=1e-9)
    text = "\n".join(rep.limits_lines())
    assert "robot limits of Unitree Go2" in text and "robot limits: PASS" in text
    for name in rl.LEGS:
        for j in rl.JOINTS:
            assert f"{name:<4}{j:<6}" in text


def _tampered(change):
    d = solved_robot_result()
    change(d)
    return validate_result(json.loads(json.dumps(d)))


def test_a_stance_force_scaled_over_a_motor_limit_fails_naming_leg_and_joint():
    rep0 = check_result(validate_result(solved_robot_result())).limits
    w = rep0.torque["RF", "kfe"]
    k = w.knot
    scale = 1.5 / w.value  # the RF knee at 1.5× its limit at that knot

    def change(d):
        d["u"][k][6:9] = [scale * f for f in d["u"][k][6:9]]

    rep = check_result(_tampered(change)).limits
    assert not rep.passed
    assert rep.torque["RF", "kfe"].value == pytest.approx(1.5)
    assert rep.torque["RF", "kfe"].knot == k
    verdict = rep.verdict()
    assert verdict.startswith("robot limits: FAIL") and "RF kfe torque 1.50× its limit" in verdict
    assert "OVER" in next(line for line in rep.lines() if line.startswith("RF  kfe"))


def test_a_foot_moved_out_of_reach_is_unreachable():
    def change(d):
        d["x"][8][13 + 3 * 1] += 0.5  # LH foot 0.5 m forwards at knot 8

    rep = check_result(_tampered(change)).limits
    assert not rep.passed and rep.reach["LH"].knot == 8 and rep.reach["LH"].value > 0.05
    assert rep.unreachable_knots["LH"] == 1
    assert rep.verdict().startswith("robot limits: FAIL: LH foot unreachable by")
    assert rep.torque["LH", "hfe"].knot != 8  # the nearest pose of an unreachable foot is not judged
    assert any(line.startswith("unreachable: LH foot at 1 knot(s)") for line in rep.lines())


def test_a_narrower_joint_range_is_a_range_excess():
    rep0 = check_result(validate_result(solved_robot_result())).limits
    top = float(rep0.q[:, 0, 1].max())  # LF hfe's largest angle

    def change(d):
        d["model"]["legs"]["LF"]["joints"]["hfe"]["upper"] = top - 0.1
        d["model"]["legs"]["LF"]["joints"]["hfe"]["lower"] = min(-1.0, top - 2.0)

    rep = check_result(_tampered(change)).limits
    assert rep.range["LF", "hfe"].value == pytest.approx(0.1)
    assert "LF hfe 5.7° outside its range" in rep.verdict()
    assert any(line.startswith("joint range excess: LF hfe 5.7° outside") for line in rep.lines())


def test_the_cli_prints_the_section_and_keeps_the_constraints_exit_code(tmp_path, capsys):
    lowered = solved_robot_result()
    worst = check_result(validate_result(solved_robot_result())).limits.torque["LH", "kfe"]
    lowered["model"]["legs"]["LH"]["joints"]["kfe"]["torque"] = 0.5 * abs(worst.extra)  # a weaker motor
    path = tmp_path / "weak.result.json"
    path.write_text(json.dumps(lowered))
    assert main(["check", str(path)]) == 0  # every constraint holds: exit 0
    out = capsys.readouterr().out
    assert "PASS: every constraint within" in out
    assert "robot limits: FAIL: LH kfe torque 2.00× its limit" in out
    assert out.index("PASS: every constraint") < out.index("robot limits of Unitree Go2")


def test_a_seed_result_prints_no_robot_limits(tmp_path, capsys):
    d = solved_result()
    assert check_result(validate_result(copy.deepcopy(d))).limits is None
    path = tmp_path / "seed.result.json"
    path.write_text(json.dumps(raw(validate_result(d))))
    assert main(["check", str(path)]) == 0
    assert "robot limits" not in capsys.readouterr().out


def test_a_speed_limit_is_shown_for_information_and_never_fails():
    rep0 = check_result(validate_result(solved_robot_result())).limits
    top = rep0.speed["LF", "kfe"].value

    def change(d):
        d["model"]["legs"]["LF"]["joints"]["kfe"]["speed"] = 0.5 * top  # slower than the plan asks

    rep = check_result(_tampered(change)).limits
    assert rep.passed
    row = next(line for line in rep.lines() if line.startswith("LF  kfe"))
    assert f"{top:.1f}/{0.5 * top:.1f} rad/s" in row
    assert "no limit" in next(line for line in rep.lines() if line.startswith("LF  hfe"))
    k = rep.speed["LF", "kfe"].knot  # the speed of the step from knot k to k + 1
    dt = float(rep.t[k + 1] - rep.t[k])
    assert top == pytest.approx(abs(rep.q[k + 1, 0, 2] - rep.q[k, 0, 2]) / dt)
