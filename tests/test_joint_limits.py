"""solver.joint_limits (nlp/joint_groups.py): the legs' kinematics and torque rows on cases
worked out by hand, the setting's one rule for files, flags and options, its refusal for a
model without legs, the problem unchanged when it is off, the initial guess, the compiled
path beside the joint groups' numpy blocks, a warm start; and (slow) the robot examples
solved and checked, the demanding one exceeding a motor limit without joint limits."""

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
from quadruped_gui.nlp import kernels
from quadruped_gui.nlp.joint_groups import (KNEE_MARGIN, RANGE_MARGIN, TORQUE_SHARE, JointTorque, LegKinematics,
                                            fk_derivatives, geometry, joint_bounds)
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


def test_the_kinematics_rows_are_the_foot_against_its_legs_reach():
    lay = Layout(1, 0, 12)
    g = LegKinematics(lay, Model())
    xs = np.zeros((1, 25))
    xs[0, 0:3] = (1.0, 2.0, 0.4)
    xs[0, 6] = 1.0  # unrotated
    # every leg straight down: its foot's centre 0.1 m out of its hip and 0.4 m below, the
    # contact point 0.02 m lower: (0.3, ±0.2, −0.42) from the CoM on the left, (0.3, 0, −0.42) on the right
    body = np.array([[0.3, 0.2, -0.42], [0.3, 0.2, -0.42], [0.3, 0.0, -0.42], [0.3, 0.0, -0.42]])
    xs[0, 13:25] = (xs[0, 0:3] + body).ravel()
    js = np.zeros((1, 12))
    np.testing.assert_allclose(g.values(xs, None, js), 0.0, atol=1e-15)
    xs[0, 13 + 3 * 2 + 0] += 0.01  # RF's foot 1 cm ahead of where its leg puts it
    v = g.values(xs, None, js).reshape(4, 3)
    np.testing.assert_allclose(v[2], [-0.01, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(v[[0, 1, 3]], 0.0, atol=1e-15)
    # the body yawed 90°: the body's (x, y) is the world's (y, −x)
    xs[0, 6:10] = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
    xs[0, 13:25] = (xs[0, 0:3] + body[:, [1, 0, 2]] * [-1.0, 1.0, 1.0]).ravel()
    np.testing.assert_allclose(g.values(xs, None, js), 0.0, atol=1e-15)
    # the body pitched 30°: the foot's centre is its contact point 0.02 m up the world's
    # vertical (not the body's), as check's robot limits take it
    a = math.radians(30.0)
    xs[0, 6:10] = (math.cos(a / 2), 0.0, math.sin(a / 2), 0.0)
    R = srbd.quat_to_rot(xs[0, 6:10])
    centre = body + [0.0, 0.0, 0.02]  # the leg straight down, body frame
    xs[0, 13:25] = (xs[0, 0:3] + centre @ R.T - [0.0, 0.0, 0.02]).ravel()
    np.testing.assert_allclose(g.values(xs, None, js), 0.0, atol=1e-15)


def test_the_torque_rows_are_the_forces_lever_arms():
    contact = np.ones((2, 4), bool)
    contact[0, 1:] = False  # LF alone in contact
    lay = Layout(2, 0, 12)
    g = JointTorque(lay, Model(), contact)
    assert g.n == 3
    xs = np.zeros((2, 25))
    xs[:, 6] = 1.0
    js = np.zeros((2, 12))  # the leg straight down, its foot 0.1 m out of the abduction axis
    us = np.zeros((1, 12))
    us[0, 0:3] = (0.0, 0.0, 100.0)  # 100 N up: 10 N·m about the abduction axis
    np.testing.assert_allclose(g.values(xs, us, js), [-10.0, 0.0, 0.0], atol=1e-12)
    us[0, 0:3] = (50.0, 0.0, 0.0)  # 50 N forward: 0.4 m below the hip flexion, 0.2 m below the knee
    np.testing.assert_allclose(g.values(xs, us, js), [0.0, 20.0, 10.0], atol=1e-12)
    xs[0, 6:10] = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # yawed 90°: the world's +y is the body's +x
    us[0, 0:3] = (0.0, 50.0, 0.0)
    np.testing.assert_allclose(g.values(xs, us, js), [0.0, 20.0, 10.0], atol=1e-12)
    # the same as the kinematics module's, and bounded by the share of the motors' limits
    tau = kinematics.joint_torques(simple_leg(), js[0, :3], us[0, :3], srbd.quat_to_rot(xs[0, 6:10]))
    np.testing.assert_allclose(g.values(xs, us, js), tau, atol=1e-12)
    lo, hi = g.bounds()
    np.testing.assert_allclose(hi, [TORQUE_SHARE * 50.0] * 3)
    np.testing.assert_allclose(lo, -hi)


def test_the_joint_bounds_are_the_ranges_less_the_margins_and_the_knee_on_its_side():
    r = library_robot("unitree_go2")

    class M:
        robot = r
    lo, hi = joint_bounds(M())
    lf = r.leg("LF")
    np.testing.assert_allclose(lo[:3], lf.lower + RANGE_MARGIN)
    np.testing.assert_allclose(hi[:3], lf.upper - RANGE_MARGIN)
    a = library_robot("anymal_c")  # its knees may turn both ways: the bounds keep each on its side

    class A:
        robot = a
    lo, hi = joint_bounds(A())
    assert hi[2] == -KNEE_MARGIN and a.leg("LF").knee == "backward"
    assert lo[5] == KNEE_MARGIN and a.leg("LH").knee == "forward"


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


def test_off_the_problem_is_unchanged_and_on_it_adds_the_angles_and_the_two_groups():
    scn = go2_scenario()
    off = QuadrupedNLP(scn, SolveOptions())
    K = off.K
    assert off.n == 37 * K - 12 and off.lay.n_joint == 0
    names = ["dynamics", "final_orientation", "no_slip", "friction", "kinematics"]
    assert [g.name for g in off.groups] == names
    on = QuadrupedNLP(scn, SolveOptions(joint_limits=True))
    assert on.n == off.n + 12 * K
    assert [g.name for g in on.groups] == names + ["leg_kinematics", "joint_torque"]
    np.testing.assert_array_equal(on.lb[:off.n], off.lb)
    np.testing.assert_array_equal(on.initial_guess()[:off.n], off.initial_guess())
    # the initial joint angles put each foot where the initial guess has it
    z = on.initial_guess()
    lk = next(g for g in on.groups if g.name == "leg_kinematics")
    args = on._args(z)[on.groups.index(lk)]
    assert np.abs(lk.values(*args)).max() < 1e-9
    # the torque rows scaled by their limits for IPOPT, the others as before
    _, g_scale = on.scaling()
    _, g_off = off.scaling()
    np.testing.assert_array_equal(g_scale[:off.m], g_off)
    torque = on.groups[-1]
    np.testing.assert_allclose(g_scale[on.offsets[-2]:], 1.0 / torque.limit)


def test_the_compiled_path_computes_the_same_numbers_with_the_joint_groups_kernels(monkeypatch):
    scn = go2_scenario()
    monkeypatch.setattr(kernels, "use_for", lambda n: False)
    plain = QuadrupedNLP(scn, SolveOptions(joint_limits=True))
    assert not plain.kernels
    kernels.warm_up()
    if not kernels.enabled():
        pytest.skip("numba could not compile the kernels here")
    monkeypatch.setattr(kernels, "use_for", lambda n: True)
    fast = QuadrupedNLP(scn, SolveOptions(joint_limits=True))
    assert fast.kernels
    plan = dict(zip((g.name for g in fast.groups), fast._jac_plan))
    assert plan["leg_kinematics"][0] == "kernel" and plan["joint_torque"][0] == "kernel"
    assert plan["dynamics"][0] == "kernel"
    rng = np.random.default_rng(4)
    z = plain.initial_guess() + 0.05 * rng.standard_normal(plain.n)
    lam = rng.standard_normal(plain.m)
    np.testing.assert_allclose(fast.constraints(z), plain.constraints(z), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fast.jacobian(z), plain.jacobian(z), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(fast.hessian(z, lam, 0.7), plain.hessian(z, lam, 0.7), rtol=1e-12, atol=1e-9)


def test_ipopt_options_of_joint_limits_only_with_them():
    # with joint limits IPOPT starts the multipliers at zero (no least-squares estimate: one
    # factorisation fewer), MUMPS pivots with a larger threshold (fewer refinements of the
    # larger KKT system's solutions) and scales by permuting scaling 6 (a cheaper analysis);
    # without them the options are unchanged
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
