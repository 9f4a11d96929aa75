"""solver.joint_limits (nlp/joint_groups.py): the rows' inverse kinematics, the torque and
range rows on cases worked out by hand, the range rows generated where a plan leaves a range,
the setting's one rule for files, flags and options, its refusal for a model without legs,
the problem unchanged when it is off, the compiled path beside the joint groups' numpy blocks,
a warm start; and (slow) the robot examples solved and checked, the demanding one exceeding a
motor limit without joint limits."""

import argparse
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from builders import EXAMPLES, ROOT, make_scenario
from quadruped_gui import srbd
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import result_to_dict, validate_result
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.files.solver_settings import SETTINGS_BY_KEY, add_arguments, settings_from_arguments, validate_settings
from quadruped_gui.model import kinematics
from quadruped_gui.model.robot import Joint, Leg, library_robot
from quadruped_gui.nlp import solve as solve_module
from quadruped_gui.nlp.joint_groups import (KNEE_MARGIN, RANGE_MARGIN, TORQUE_SHARE, FootIK, JointRange, JointTorque,
                                            RangeWatch, fk_derivatives, geometry, range_bounds, range_rows)
from quadruped_gui.nlp.sparse import Layout
from quadruped_gui.srbd import LEGS
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve, solve_options
from quadruped_gui.verify.check import check_result

GO2_Z = 0.267
ROBOT_EXAMPLES = ("go2_trot", "anymal_c_trot", "spot_trot", "b2_trot", "go2_payload_jump")


def simple_leg(name="LF", hfe_offset=(0.0, 0.0)):
    """A leg easy by hand: thigh and shank 0.2 m, the leg's plane 0.1 m outwards of the hip."""
    j = Joint(lower=-3.0, upper=3.0, torque=50.0, speed=None)
    return Leg(name=name, hip=(0.3, 0.1, 0.0), foot=(0.3, 0.2, -0.4), hfe_offset=hfe_offset, abduction_offset=0.1,
               thigh=0.2, shank=0.2, knee="backward", foot_radius=0.02, joints=(j, j, j))


def go2_scenario(**kw):
    return make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot", "trot"],
                         start=(0.0, 0.0, GO2_Z), goal=(0.3, 0.0, GO2_Z), model={"robot": "unitree_go2"}, **kw)


# The leg's kinematics by hand --------------------------------------------------------------

def test_the_foot_position_and_its_derivatives_by_hand():
    g = geometry([simple_leg()])
    # straight down: the foot 0.4 m below the leg's plane, 0.1 m out
    p, J = fk_derivatives(g, np.array([[0.0, 0.0, 0.0]]), 1)
    np.testing.assert_allclose(p[0], [0.0, 0.1, -0.4], atol=1e-15)
    # ∂p/∂haa = e_x × p; ∂p/∂hfe: the whole leg swings about y (0.4 m); ∂p/∂kfe: the shank (0.2 m)
    np.testing.assert_allclose(J[0], [[0.0, -0.4, -0.2], [0.4, 0.0, 0.0], [0.1, 0.0, 0.0]], atol=1e-15)
    # shank turned a right angle back (kfe = −π/2): the foot 0.2 m ahead, 0.2 m down; then abducted π/2
    p = fk_derivatives(g, np.array([[0.0, 0.0, -math.pi / 2], [math.pi / 2, 0.0, -math.pi / 2]]), 0)[0]
    np.testing.assert_allclose(p, [[0.2, 0.1, -0.2], [0.2, 0.2, 0.1]], atol=1e-15)


@pytest.mark.parametrize("robot", ["unitree_go2", "anymal_c", "spot"])
def test_the_foot_position_and_jacobian_are_the_kinematics_modules(robot):
    r = library_robot(robot)
    legs = [r.leg(n) for n in LEGS]
    th = np.random.default_rng(1).uniform(-1.5, 1.5, (7, 4, 3))
    p, J = fk_derivatives(geometry(legs), th, 1)
    for i, leg in enumerate(legs):
        np.testing.assert_allclose(p[:, i], kinematics.foot_position(leg, th[:, i]), atol=1e-14)
        np.testing.assert_allclose(J[:, i], kinematics.foot_jacobian(leg, th[:, i]), atol=1e-14)


def test_the_second_and_third_derivatives_match_finite_differences():
    r = library_robot("anymal_c")
    g = geometry([r.leg(n) for n in LEGS])
    th = np.random.default_rng(2).uniform(-2.0, 2.0, (5, 4, 3))
    _, _, H, T = fk_derivatives(g, th, 3)
    eps = 1e-6
    for b in range(3):
        d = np.zeros(3)
        d[b] = eps
        _, jp, hp = fk_derivatives(g, th + d, 2)
        _, jm, hm = fk_derivatives(g, th - d, 2)
        np.testing.assert_allclose(H[..., b], (jp - jm) / (2 * eps), atol=1e-8)
        np.testing.assert_allclose(T[..., b], (hp - hm) / (2 * eps), atol=1e-8)


# The rows by hand ----------------------------------------------------------------------------

class OneLegRobot:
    """A model's ``robot`` with four copies of ``simple_leg`` (for the groups)."""

    def __init__(self):
        self.legs = [simple_leg(n) for n in LEGS]

    def leg(self, name):
        return next(g for g in self.legs if g.name == name)


class Model:
    robot = OneLegRobot()
    feet = ((0.3, 0.2, -0.42),) * 4


#: ``simple_leg``'s shank turned a right angle back (kfe = −π/2): the foot's centre 0.2 m ahead
#: of the hip, 0.1 m out, 0.2 m down; its contact point 0.02 m lower
BENT = np.array([0.0, 0.0, -math.pi / 2])
BENT_FOOT = np.array([0.2, 0.1, -0.2])


def feet_at(th):
    """(4, 3) each ``simple_leg``'s foot centre from its hip at angles ``th`` (the right legs'
    planes on their own side)."""
    return np.array([kinematics.foot_position(simple_leg(n), th) for n in LEGS])


def _states(centres, quat=(1.0, 0.0, 0.0, 0.0), p=(1.0, 2.0, 0.4)):
    """One knot's state with the CoM at ``p`` and each foot's centre at ``centres`` (4, 3)
    relative to its hip (body frame; ``simple_leg``'s hips, left and right alike)."""
    xs = np.zeros((2, 25))
    xs[:, 0:3] = p
    xs[:, 6:10] = quat
    R = srbd.quat_to_rot(np.asarray(quat, float))
    hip = np.array(simple_leg().hip)
    for n in range(4):
        contact = np.asarray(p) + R @ (centres[n] + hip) - [0.0, 0.0, 0.02]
        xs[:, 13 + 3 * n:16 + 3 * n] = contact
    return xs


def test_the_rows_inverse_kinematics_takes_each_foots_centre_from_its_hip():
    k, i = np.zeros(4, np.int64), np.arange(4)
    ik = FootIK(Model(), k, i)
    # unrotated: the angles of the leg bent by hand
    s = ik.at(_states(feet_at(BENT)))
    np.testing.assert_allclose(feet_at(BENT)[0], BENT_FOOT, atol=1e-15)
    np.testing.assert_allclose(s.th, [BENT] * 4, atol=1e-12)
    assert not s.bent.any()
    # yawed 90° and pitched 30°: the same, the foot's centre its contact point 0.02 m up the
    # world's vertical (as check's robot limits take it)
    a = math.radians(30.0)
    yaw = np.array([math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])
    pitch = np.array([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0])
    for q in (yaw, srbd.quat_mul(yaw, pitch)):
        np.testing.assert_allclose(ik.at(_states(feet_at(BENT), quat=q)).th, [BENT] * 4, atol=1e-12)
    # the same angles as the kinematics module's inverse, and ∂θ/∂y = J⁻¹
    rng = np.random.default_rng(5)
    th = np.column_stack([rng.uniform(-0.3, 0.3, 4), rng.uniform(-0.5, 0.5, 4), rng.uniform(-1.8, -0.3, 4)])
    s = ik.at(_states(np.array([kinematics.foot_position(simple_leg(n), th[i]) for i, n in enumerate(LEGS)])))
    assert not s.bent.any()
    np.testing.assert_allclose(s.th, th, atol=1e-10)
    for i, n in enumerate(LEGS):
        np.testing.assert_allclose(s.A[i], np.linalg.inv(kinematics.foot_jacobian(simple_leg(n), th[i])), atol=1e-9)


def test_beyond_reach_the_rows_see_a_leg_that_will_not_stretch():
    # the rows' angles are exact while the knee is KNEE_MARGIN from straight; beyond, and
    # beyond the leg's reach, bent smoothly: a value, bounded derivatives, no jump
    ik = FootIK(Model(), np.zeros(1, np.int64), np.zeros(1, np.int64))
    down = lambda r: _states(feet_at(np.zeros(3)) * [1.0, 1.0, r / 0.4])  # noqa: E731  (straight below, r from the hip)
    r_edge = 2 * 0.2 * math.cos(KNEE_MARGIN / 2)  # the leg's length with the knee at the margin
    s = ik.at(down(r_edge - 1e-9))
    assert not s.bent[0]
    th_in, A_in = s.th[0].copy(), s.A[0].copy()
    s = ik.at(down(r_edge + 1e-9))
    assert s.bent[0]
    np.testing.assert_allclose(s.th[0], th_in, atol=1e-5)
    np.testing.assert_allclose(s.A[0], A_in, rtol=1e-3, atol=1e-3)
    for r in (0.41, 0.45, 0.6, 1.0):  # beyond reach (0.4 m)
        s = ik.at(down(r))
        assert np.all(np.isfinite(s.th)) and np.all(np.isfinite(s.A)) and np.all(np.isfinite(s.th2))
        assert 0.02 < abs(s.th[0, 2]) < KNEE_MARGIN
        assert np.abs(s.A).max() < 1e3
    # and RangeWatch, by the exact inverse kinematics, calls such a knee out of its range
    watch = RangeWatch(Model(), 2)
    assert {tuple(r) for r in watch.outside(down(0.45))} == {(1, n, 2) for n in range(4)}
    assert len(watch.outside(down(0.3))) == 0


def test_the_torque_rows_are_the_forces_lever_arms():
    contact = np.ones((2, 4), bool)
    contact[0, 1:] = False  # LF alone in contact
    lay = Layout(2)
    g = JointTorque(lay, Model(), contact)
    assert g.n == 3
    xs = _states(feet_at(BENT))  # the shank a right angle back: the knee 0.2 m below the hip
    us = np.zeros((1, 12))
    us[0, 0:3] = (0.0, 0.0, 100.0)  # 100 N up at (0.2, 0.1, −0.2) from the hip, (0.2, 0, 0) from the knee:
    np.testing.assert_allclose(g.values(xs, us), [-10.0, 20.0, 20.0], atol=1e-12)
    us[0, 0:3] = (50.0, 0.0, 0.0)  # 50 N forward: 0.2 m below the hip flexion, level with the knee
    np.testing.assert_allclose(g.values(xs, us), [0.0, 10.0, 0.0], atol=1e-12)
    yaw = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # yawed 90°: the world's +y is the body's +x
    xs = _states(feet_at(BENT), quat=yaw)
    us[0, 0:3] = (0.0, 50.0, 0.0)
    np.testing.assert_allclose(g.values(xs, us), [0.0, 10.0, 0.0], atol=1e-12)
    # the same as the kinematics module's, and bounded by the share of the motors' limits
    tau = kinematics.joint_torques(simple_leg(), BENT, us[0, :3], srbd.quat_to_rot(xs[0, 6:10]))
    np.testing.assert_allclose(g.values(xs, us), tau, atol=1e-12)
    lo, hi = g.bounds()
    np.testing.assert_allclose(hi, [TORQUE_SHARE * 50.0] * 3)
    np.testing.assert_allclose(lo, -hi)


def test_the_range_rows_are_the_angles_against_the_ranges_less_the_margins():
    r = library_robot("unitree_go2")
    lf = r.leg("LF")
    lo, hi = range_bounds(lf)
    np.testing.assert_allclose(lo, lf.lower + RANGE_MARGIN)
    np.testing.assert_allclose(hi, lf.upper - RANGE_MARGIN)
    a = library_robot("anymal_c")  # knees that may turn all ways: each kept on its side of straight
    lo, hi = range_bounds(a.leg("LF"))
    assert a.leg("LF").knee == "backward" and (lo[2], hi[2]) == (-math.pi + KNEE_MARGIN, -KNEE_MARGIN)
    lo, hi = range_bounds(a.leg("LH"))
    assert a.leg("LH").knee == "forward" and (lo[2], hi[2]) == (KNEE_MARGIN, math.pi - KNEE_MARGIN)
    # rows at two joints of one knot: the angles of the foot where it stands, in radians
    g = JointRange(Layout(2), Model(), np.array([[1, 0, 2], [1, 3, 0]]))
    assert g.n == 2
    th = BENT + [0.3, 0.0, 0.0]  # abducted 0.3 rad
    xs = _states(feet_at(th))
    np.testing.assert_allclose(g.values(xs, None), [-math.pi / 2, 0.3], atol=1e-12)
    lo, hi = g.bounds()
    np.testing.assert_allclose(lo, [-3.0 + RANGE_MARGIN, -3.0 + RANGE_MARGIN])
    np.testing.assert_allclose(hi, [-KNEE_MARGIN, 3.0 - RANGE_MARGIN])


def test_range_rows_are_added_around_the_knots_where_a_joint_leaves_its_range():
    watch = RangeWatch(Model(), 10)
    xs = np.repeat(_states(feet_at(BENT))[:1], 10, axis=0)
    assert range_rows(watch, xs, None, 10) is None
    far = _states(feet_at(np.zeros(3)) * [1.0, 1.0, 0.45 / 0.4])[0]  # beyond reach: the knee's rows
    xs[5, 13:16] = far[13:16]  # LF at knot 5
    rows = range_rows(watch, xs, None, 10, spread=2)
    np.testing.assert_array_equal(rows, [[k, 0, 2] for k in range(3, 8)])
    # with the last solve's rows kept, and at every knot but the first for the last round
    rows = range_rows(watch, xs, np.array([[1, 3, 1]]), 10, spread=None)
    np.testing.assert_array_equal(rows, [[1, 0, 2], [1, 3, 1]] + [[k, 0, 2] for k in range(2, 10)])


def big_box_scenario():
    """A Go2 trotting 0.9 m in 1.5 s with its boxes 6 cm longer fore and aft and deeper than its
    joints allow: without joint limits the plan takes knees out of their ranges."""
    from quadruped_gui.model.robot_model import robot_model
    m = robot_model(library_robot("unitree_go2"))
    lo, hi = np.array(m.boxes[0]), np.array(m.boxes[1])
    boxes = {leg: {"lower": (lo[n] - [0.06, 0.0, 0.06]).tolist(), "upper": (hi[n] + [0.06, 0.0, 0.0]).tolist()}
             for n, leg in enumerate(LEGS)}
    return make_scenario(total_time=1.5, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot"] * 3,
                         start=(0.0, 0.0, GO2_Z), goal=(0.9, 0.0, GO2_Z), model={"robot": "unitree_go2", "boxes": boxes})


def test_a_plan_that_leaves_a_joint_range_is_solved_again_with_rows_there(monkeypatch):
    scn = big_box_scenario()
    free = solve(scn, SolveOptions())
    assert free.status == "optimal"
    assert not within_limits(scn, free.x, free.u)[1]  # (a knee beyond its range)
    rounds = []
    real = solve_module.QuadrupedNLP

    def counted(*a, **kw):
        rounds.append(kw.get("range_rows"))
        return real(*a, **kw)
    monkeypatch.setattr(solve_module, "QuadrupedNLP", counted)
    r = solve(scn, SolveOptions(joint_limits=True))
    assert r.status == "optimal", r.message
    assert rounds[0] is None and len(rounds) >= 2 and len(rounds[-1]) > 0
    worst, ok = within_limits(scn, r.x, r.u)
    assert ok and worst <= TORQUE_SHARE + 1e-6
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r, SolveOptions(joint_limits=True)))))
    assert check_result(d).passed
    # iterations are counted over the rounds
    assert r.iterations > 0


# The setting ---------------------------------------------------------------------------------

def test_the_setting_is_one_row_for_files_flags_and_options():
    s = SETTINGS_BY_KEY["joint_limits"]
    assert s.default is False and s.is_switch and s.flag == "--joint-limits"
    assert validate_settings({"joint_limits": True}) == {"joint_limits": True}
    with pytest.raises(InputError, match="solver.joint_limits: expected true or false, got 'yes'"):
        validate_settings({"joint_limits": "yes"})
    with pytest.raises(InputError, match="solver.joint_limits: expected true or false, got 1"):
        validate_settings({"joint_limits": 1})
    assert s.parse("on") is True and s.parse("False") is False
    with pytest.raises(InputError, match="joint limits: expected true or false"):
        s.parse("maybe")
    p = argparse.ArgumentParser()
    add_arguments(p)
    assert settings_from_arguments(p.parse_args([])) == {}
    assert settings_from_arguments(p.parse_args(["--joint-limits"])) == {"joint_limits": True}
    assert settings_from_arguments(p.parse_args(["--no-joint-limits"]), {"joint_limits": True}) == {
        "joint_limits": False}
    assert solve_options({"joint_limits": True}).joint_limits is True
    assert SolveOptions().joint_limits is False


def test_a_model_without_legs_is_refused_naming_the_setting(tmp_path):
    with pytest.raises(InputError, match="solver.joint_limits: the model has no legs"):
        QuadrupedNLP(make_scenario(), SolveOptions(joint_limits=True))
    d = json.loads((EXAMPLES / "walk.json").read_text())
    d["solver"] = {"joint_limits": True}
    p = tmp_path / "walk.json"
    p.write_text(json.dumps(d))
    for args in ([str(p)], [str(EXAMPLES / "walk.json"), "--joint-limits"]):
        run = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", *args], capture_output=True, text=True,
                             cwd=ROOT, timeout=120)
        assert run.returncode == 2, run.stderr
        assert "solver.joint_limits: the model has no legs" in run.stderr and "Traceback" not in run.stderr


def test_off_the_problem_is_unchanged_and_on_it_adds_the_torque_rows_and_no_variables():
    scn = go2_scenario()
    off = QuadrupedNLP(scn, SolveOptions())
    K = off.K
    assert off.n == 37 * K - 12
    names = ["dynamics", "final_orientation", "no_slip", "friction", "kinematics"]
    assert [g.name for g in off.groups] == names
    on = QuadrupedNLP(scn, SolveOptions(joint_limits=True))
    assert on.n == off.n
    assert [g.name for g in on.groups] == names + ["joint_torque"]
    assert on.groups[-1].n == 3 * int(on.contact[:-1].sum())  # three rows per leg and interval in contact
    np.testing.assert_array_equal(on.lb, off.lb)
    np.testing.assert_array_equal(on.initial_guess(), off.initial_guess())
    rows = np.array([[3, 1, 2], [4, 1, 2]])
    ranged = QuadrupedNLP(scn, SolveOptions(joint_limits=True), range_rows=rows)
    assert [g.name for g in ranged.groups] == names + ["joint_torque", "joint_range"] and ranged.groups[-1].n == 2
    # the torque rows scaled by their limits for IPOPT, the others as before
    _, g_scale = on.scaling()
    _, g_off = off.scaling()
    np.testing.assert_array_equal(g_scale[:off.m], g_off)
    torque = on.groups[-1]
    np.testing.assert_allclose(g_scale[on.offsets[-2]:], 1.0 / torque.limit)


def test_the_joint_groups_blocks_are_summed_beside_the_kernels():
    # the joint rows are numpy blocks, added by bincount into the arrays the kernels fill:
    # the same numbers as with every group by its numpy blocks (tests/reference_blocks.py)
    from reference_blocks import numpy_arrays
    scn = go2_scenario()
    rows = np.array([[k, i, 2] for k in range(1, 8) for i in range(4)])
    nlp = QuadrupedNLP(scn, SolveOptions(joint_limits=True), range_rows=rows)
    plan = dict(zip((g.name for g in nlp.groups), nlp._jac_plan))
    assert plan["joint_torque"][0] == "blocks" and plan["joint_range"][0] == "blocks"
    assert plan["dynamics"][0] == "kernel"
    rng = np.random.default_rng(4)
    z = nlp.initial_guess() + 0.05 * rng.standard_normal(nlp.n)
    lam = rng.standard_normal(nlp.m)
    c, jac, hess = numpy_arrays(nlp, z, lam, 0.7)
    np.testing.assert_allclose(nlp.constraints(z), c, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nlp.jacobian(z), jac, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(nlp.hessian(z, lam, 0.7), hess, rtol=1e-12, atol=1e-9)


def test_ipopt_options_of_joint_limits_only_with_them():
    # with joint limits IPOPT starts the multipliers at zero (no least-squares estimate: one
    # factorisation fewer), MUMPS pivots with a larger threshold (fewer refinements) and scales
    # by permuting scaling 6 (a cheaper analysis); without them the options are unchanged
    from quadruped_gui.nlp.problem import JOINT_LIMITS_OPTIONS, ipopt_options
    for k in (41, 201):
        for tr in ("euler", "accurate"):
            on = ipopt_options(SolveOptions(joint_limits=True, transcription=tr), k)
            off = ipopt_options(SolveOptions(transcription=tr), k)
            assert on == {**off, **JOINT_LIMITS_OPTIONS}
            assert not set(JOINT_LIMITS_OPTIONS) & set(off)
    assert JOINT_LIMITS_OPTIONS == {"constr_mult_init_max": 0.0, "mumps_pivtol": 1e-4, "mumps_permuting_scaling": 6}
    other = ipopt_options(SolveOptions(joint_limits=True, linear_solver="ma27"), 41)
    assert "mumps_pivtol" not in other and "mumps_permuting_scaling" not in other
    # the options' solves: same optimum as with IPOPT's defaults
    scn = go2_scenario()
    mine = solve(scn, SolveOptions(joint_limits=True))
    defaults = solve(scn, SolveOptions(joint_limits=True, extra_ipopt={"constr_mult_init_max": 1000.0,
                                                                         "mumps_pivtol": 1e-6,
                                                                         "mumps_permuting_scaling": 7}))
    assert mine.status == defaults.status == "optimal"
    assert abs(mine.objective - defaults.objective) < 1e-6 * abs(defaults.objective)


def within_limits(scn, x, u, share=1.0):
    """The largest torque / limit of a plan by the kinematics module's own inverse kinematics,
    and whether every foot is reachable with every joint in range."""
    rot = srbd.quat_to_rot(x[:, 6:10])
    feet = x[:, 13:25].reshape(-1, 4, 3)
    worst, ok = 0.0, True
    for i, name in enumerate(LEGS):
        leg = scn.model.robot.leg(name)
        rel = np.einsum("kji,kj->ki", rot, feet[:, i] - x[:, :3]) + [0.0, 0.0, leg.foot_radius] - np.array(leg.hip)
        ik = kinematics.inverse_kinematics(leg, rel)
        ok = ok and bool(ik.reachable.all() and ik.in_range.all())
        tau = kinematics.joint_torques(leg, ik.q[:-1], u[:, 3 * i:3 * i + 3], rot[:-1])
        worst = max(worst, float((np.abs(tau) / leg.torque_limit).max()))
    return worst, ok


def test_a_solve_with_joint_limits_keeps_them_and_a_warm_start_from_it_converges():
    scn = go2_scenario(name="go2 joints")
    r = solve(scn, SolveOptions(joint_limits=True))
    assert r.status == "optimal", r.message
    worst, ok = within_limits(scn, r.x, r.u)
    assert ok and worst <= TORQUE_SHARE + 1e-6
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r, SolveOptions(joint_limits=True)))))
    assert d["options"]["joint_limits"] is True
    assert check_result(d).passed
    warm = solve(scn, SolveOptions(joint_limits=True), warm_start=d)
    assert warm.status == "optimal" and warm.iterations < r.iterations


# The examples (slow) -------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOT_EXAMPLES)
def test_each_robot_example_solves_within_its_joint_limits_and_passes_check(name, tmp_path):
    path = EXAMPLES / f"{name}.json"
    assert json.loads(path.read_text())["solver"] == {"joint_limits": True}
    out = tmp_path / "r.json"
    run = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(path), "--quiet", "--out", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "optimal" in run.stdout
    check = subprocess.run([sys.executable, "-m", "quadruped_gui", "check", str(out)], capture_output=True, text=True,
                           cwd=ROOT, timeout=300)
    assert check.returncode == 0 and "PASS" in check.stdout, check.stdout + check.stderr
    assert "robot limits: PASS" in check.stdout, check.stdout
    scn = load_scenario(path)
    assert scn.initial.position[2] == pytest.approx(scn.model.robot.stand_height, abs=1e-3)
    d = json.loads(out.read_text())
    worst, ok = within_limits(scn, np.array(d["x"]), np.array(d["u"]))
    assert ok and worst <= TORQUE_SHARE + 1e-6, worst


@pytest.mark.slow
def test_the_go2_trot_run_over_its_motors_keeps_them_with_joint_limits(tmp_path):
    """go2_trot_run asks up to 1.9 times a motor's torque without joint limits; with them
    check's own robot limits pass (its foot centre and the solver's agree: a body pitched in
    the run once put them 4 % apart)."""
    out = tmp_path / "r.json"
    run = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(EXAMPLES / "go2_trot_run.json"),
                          "--joint-limits", "--quiet", "--out", str(out)], capture_output=True, text=True, cwd=ROOT,
                         timeout=600)
    assert run.returncode == 0 and "optimal" in run.stdout, run.stdout + run.stderr
    check = subprocess.run([sys.executable, "-m", "quadruped_gui", "check", str(out)], capture_output=True, text=True,
                           cwd=ROOT, timeout=300)
    assert check.returncode == 0 and "robot limits: PASS" in check.stdout, check.stdout


@pytest.mark.slow
def test_the_payload_jump_asks_more_than_a_motor_gives_without_joint_limits():
    scn = load_scenario(EXAMPLES / "go2_payload_jump.json")
    r = solve(scn, SolveOptions(joint_limits=False))
    assert r.status == "optimal", r.message
    worst, _ = within_limits(scn, r.x, r.u)
    assert worst > 1.1, worst  # (1.23: the hip abduction motors)
    on = solve(scn, SolveOptions(joint_limits=True))
    assert on.status == "optimal"
    worst_on, ok = within_limits(scn, on.x, on.u)
    assert ok and worst_on <= TORQUE_SHARE + 1e-6
