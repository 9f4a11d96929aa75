import json
import threading

import numpy as np
import pytest
from scipy import sparse

from builders import make_scenario
from quadruped_gui import srbd
from quadruped_gui.verify.check import check_result
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import result_to_dict, validate_result
from quadruped_gui.srbd import FEET, exp_step, exp_step_hessian
from quadruped_gui.trajopt import INF, QuadrupedNLP, SolveOptions, solve


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-4, 0.05, 0.3, 1.0, 3.0, 30.0])
def test_exp_step_derivatives(scale):
    rng = np.random.default_rng(7)
    dt = 0.1
    w = scale * rng.standard_normal((3, 3)) if scale else np.zeros((3, 3))
    e, jac = exp_step(w, dt)
    np.testing.assert_allclose(np.linalg.norm(e, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(e, srbd.quat_exp(0.5 * dt * w), atol=1e-14)
    wts = rng.standard_normal((3, 4))
    hess = exp_step_hessian(w, dt, wts)
    eps = 1e-6
    for j in range(3):
        d = np.zeros(3)
        d[j] = eps
        ep, jp = exp_step(w + d, dt)
        em, jm = exp_step(w - d, dt)
        np.testing.assert_allclose(jac[:, :, j], (ep - em) / (2 * eps), atol=1e-9)
        fd = np.einsum("ki,kil->kl", wts, (jp - jm) / (2 * eps))
        np.testing.assert_allclose(hess[:, j, :], fd, atol=1e-8)


def dense_jacobian(nlp, z):
    return sparse.coo_matrix((nlp.jacobian(z), nlp.jacobianstructure()), shape=(nlp.m, nlp.n)).toarray()


@pytest.mark.parametrize("seed, unit_q, objective, transcription", [
    (0, False, "regularised", "euler"), (1, True, "regularised", "euler"), (2, False, "zero", "euler"),
    (4, False, "regularised", "accurate")])
def test_whole_problem_jacobian_and_hessian_match_finite_differences(seed, unit_q, objective, transcription):
    scn = make_scenario(total_time=0.5, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot"],
                        goal=(1.2, 1.1, 0.45), goal_euler=(30.0, 5.0, -5.0))
    nlp = QuadrupedNLP(scn, SolveOptions(unit_quaternion_constraint=unit_q, objective=objective,
                                         transcription=transcription))
    rng = np.random.default_rng(seed)
    z = nlp.initial_guess() + 0.2 * rng.standard_normal(nlp.n)
    z[nlp.lay.n_x:nlp.lay.n_xu] *= 50.0  # forces of realistic size
    free = np.ones(nlp.n, bool)
    if transcription == "accurate":  # its blocks of swing legs' fixed forces are not declared
        free = nlp.lb < nlp.ub
        z[~free] = nlp.lb[~free]
    lam = rng.standard_normal(nlp.m)
    sigma = 0.7
    eps = 1e-6
    jac = dense_jacobian(nlp, z)
    h = sparse.coo_matrix((nlp.hessian(z, lam, sigma), nlp.hessianstructure()), shape=(nlp.n, nlp.n)).toarray()
    rows, cols = nlp.hessianstructure()
    assert (rows >= cols).all()  # lower triangle only
    h = h + np.tril(h, -1).T
    jfd = np.zeros_like(jac)
    hfd = np.zeros_like(h)
    gfd = np.zeros(nlp.n)

    def grad_lagrangian(z):
        return sigma * nlp.gradient(z) + dense_jacobian(nlp, z).T @ lam

    for j in range(nlp.n):
        d = np.zeros(nlp.n)
        d[j] = eps
        jfd[:, j] = (nlp.constraints(z + d) - nlp.constraints(z - d)) / (2 * eps)
        hfd[:, j] = (grad_lagrangian(z + d) - grad_lagrangian(z - d)) / (2 * eps)
        gfd[j] = (nlp.objective(z + d) - nlp.objective(z - d)) / (2 * eps)
    np.testing.assert_allclose(nlp.gradient(z), gfd, atol=1e-6 * max(1.0, np.abs(gfd).max()))
    # the dense comparison covers the entries outside the declared structures too
    both = free[:, None] & free[None, :]
    np.testing.assert_allclose(jac[:, free], jfd[:, free], atol=1e-6 * max(1.0, np.abs(jfd).max()))
    np.testing.assert_allclose(h[both], hfd[both], atol=1e-6 * max(1.0, np.abs(hfd).max()))
    mask = np.zeros_like(jac, dtype=bool)
    mask[nlp.jac.rows, nlp.jac.cols] = True
    assert np.abs(jfd[~mask & free[None, :]]).max(initial=0.0) < 1e-7


GROUPS = [("euler", "dynamics"), ("accurate", "dynamics"), ("euler", "final_orientation"),
          ("euler", "no_slip"), ("euler", "friction"), ("euler", "kinematics"), ("euler", "unit_quaternion"),
          ("terrain", "terrain_contact"), ("terrain", "stance_slope"), ("terrain", "stance_gap"),
          ("terrain", "swing_clearance"), ("terrain", "terrain_friction"),
          ("joints", "joint_torque"), ("joints", "joint_range"), ("joints-accurate", "joint_torque")]

#: a terrain under the group problem's feet: a turned box, a ramp and a gap whose blended
#: edges (2 cm wide here) the randomised feet reach, so the derivatives are seen in them
FD_TERRAIN = {"edge_smoothing": 0.3, "features": [
    {"kind": "box", "center": [1.25, 0.85], "size": [0.5, 0.6], "height": 0.06, "yaw_deg": 20.0},
    {"kind": "ramp", "start": [0.6, 1.3], "direction_deg": 10.0, "width": 1.0, "length": 0.8, "rise": 0.1},
    {"kind": "gap", "start": [1.0, 0.9], "direction_deg": 90.0, "width": 0.2, "length": 0.3, "depth": 0.05}]}


def _group_problem(transcription="euler"):
    if transcription.startswith("joints"):  # a Go2 turning and tilting, with its joint limits
        scn = make_scenario(total_time=0.5, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot"],
                            start=(0.0, 0.0, 0.267), goal=(0.15, 0.05, 0.25), goal_euler=(20.0, 5.0, -5.0),
                            model={"robot": "unitree_go2"})
        rows = np.array([[k, i, j] for k in range(1, scn.timing.n_knots) for i in range(4) for j in range(3)])
        return QuadrupedNLP(scn, SolveOptions(joint_limits=True,
                                              transcription="accurate" if transcription.endswith("accurate") else "euler"),
                            range_rows=rows)
    terrain = transcription == "terrain"
    scn = make_scenario(total_time=1.0 if terrain else 0.5, cycle_period=0.5, gait_period=0.25, dt=0.05,
                        presets=["trot"] * (2 if terrain else 1), goal=(1.2, 1.1, 0.45), goal_euler=(30.0, 5.0, -5.0),
                        model={"swing_clearance": 0.02, "swing_height": 0.04} if terrain else None,
                        terrain=FD_TERRAIN if terrain else None)
    return QuadrupedNLP(scn, SolveOptions(unit_quaternion_constraint=True,
                                          transcription="euler" if terrain else transcription))


def _dense(blocks, raw, shape):
    rows = np.concatenate([b.rows() for b in blocks.values()])
    cols = np.concatenate([b.cols() for b in blocks.values()])
    return sparse.coo_matrix((np.concatenate(raw), (rows, cols)), shape=shape).toarray()


def _worst_block(blocks, err):
    """Name of the declared block holding the largest entry of ``err`` (for messages)."""
    r, c = np.unravel_index(np.argmax(np.abs(err)), err.shape)
    for name, b in blocks.items():
        hit = (b.rows() == r) & (b.cols() == c)
        if hit.any() or ((b.rows() == c) & (b.cols() == r)).any():
            return f"block {name!r} (entry {r}, {c})"
    return f"undeclared entry ({r}, {c})"


@pytest.mark.parametrize("transcription, name", GROUPS, ids=[f"{t}-{n}" for t, n in GROUPS])
def test_group_derivatives_match_finite_differences(transcription, name, monkeypatch):
    from quadruped_gui.nlp import terrain_groups
    monkeypatch.setattr(terrain_groups, "SWING_HESSIAN", "exact")  # (the solve's is its convex part)
    nlp = _group_problem(transcription)
    gi = next(i for i, g in enumerate(nlp.groups) if g.name == name)
    g = nlp.groups[gi]
    assert g.n > 0
    rng = np.random.default_rng(3)
    z = nlp.initial_guess() + 0.2 * rng.standard_normal(nlp.n)
    z[nlp.lay.n_x:nlp.lay.n_xu] *= 50.0  # forces of realistic size
    # Variables fixed by their bounds (swing forces, the start) are parameters to IPOPT:
    # they sit at their value, and derivatives are compared in the free variables.
    free = nlp.lb < nlp.ub
    z[~free] = nlp.lb[~free]
    lam = rng.standard_normal(g.n)
    eps = 1e-6

    def args(z):
        return nlp._args(z)[gi]

    def jac(z):
        return _dense(g.jac, g.jac_values(*args(z)), (g.n, nlp.n))

    j = jac(z)
    jfd = np.zeros_like(j)
    hfd = np.zeros((nlp.n, nlp.n))
    for k in range(nlp.n):
        d = np.zeros(nlp.n)
        d[k] = eps
        jfd[:, k] = (g.values(*args(z + d)) - g.values(*args(z - d))) / (2 * eps)
        if g.hess:
            hfd[:, k] = (jac(z + d).T @ lam - jac(z - d).T @ lam) / (2 * eps)
    tol = 1e-6 * max(1.0, np.abs(jfd).max())
    err = (j - jfd) * free[None, :]
    assert np.abs(err).max() <= tol, f"{name} Jacobian: {_worst_block(g.jac, err)} off by {np.abs(err).max():.3g}"
    if g.hess:
        a = _dense(g.hess, g.hess_values(*args(z), lam), (nlp.n, nlp.n))
        h = a + a.T - np.diag(np.diag(a))
    else:
        h = np.zeros_like(hfd)
    err = (h - hfd) * (free[:, None] & free[None, :])
    tol = 1e-6 * max(1.0, np.abs(hfd).max())
    assert np.abs(err).max() <= tol, f"{name} Hessian: {_worst_block(g.hess, err)} off by {np.abs(err).max():.3g}"


def test_regulariser_derivatives_match_finite_differences():
    nlp = _group_problem()
    rng = np.random.default_rng(5)
    z = nlp.initial_guess() + 0.2 * rng.standard_normal(nlp.n)
    z[nlp.lay.n_x:] *= 50.0
    reg, eps = nlp.reg, 1e-6
    gfd, hfd = np.zeros(nlp.n), np.zeros((nlp.n, nlp.n))
    for k in range(nlp.n):
        d = np.zeros(nlp.n)
        d[k] = eps
        gfd[k] = (reg.value(z + d) - reg.value(z - d)) / (2 * eps)
        hfd[:, k] = (reg.gradient(z + d) - reg.gradient(z - d)) / (2 * eps)
    np.testing.assert_allclose(reg.gradient(z), gfd, atol=1e-6 * max(1.0, np.abs(gfd).max()))
    a = sparse.coo_matrix((reg.h_vals, (reg.h_rows, reg.h_cols)), shape=(nlp.n, nlp.n)).toarray()
    np.testing.assert_allclose(a + np.tril(a, -1).T, hfd, atol=1e-6 * max(1.0, np.abs(hfd).max()))


def test_block_values_are_paired_by_name():
    from reference_blocks import reference
    nlp = _group_problem()
    g = reference(nlp.groups[0])  # (the dynamics' numpy blocks)
    xs, us = nlp.lay.split(nlp.initial_guess())
    parts = g.jac_parts(xs, us)
    parts.pop("q/w0")
    from quadruped_gui.nlp.sparse import take_blocks
    with pytest.raises(ValueError, match="q/w0"):
        take_blocks(g.jac, parts, g.name)


def test_structure_is_fixed_and_declared():
    scn = make_scenario()
    nlp = QuadrupedNLP(scn)
    r1, c1 = nlp.jacobianstructure()
    z = nlp.initial_guess()
    z[:] = 0.0  # values that vanish do not change the structure
    assert len(nlp.jacobian(z)) == len(r1) == nlp.jac.nnz
    assert len(nlp.hessian(z, np.zeros(nlp.m), 1.0)) == nlp.hess.nnz
    r2, c2 = nlp.jacobianstructure()
    assert (r1 == r2).all() and (c1 == c2).all()
    assert nlp.n == 37 * scn.timing.n_knots - 12


def test_bounds_fix_start_goal_and_contacts():
    scn = make_scenario(goal_euler=(200.0, 0, 0))
    nlp = QuadrupedNLP(scn)
    K = nlp.K
    xl = nlp.lb[:25 * K].reshape(K, 25)
    xu = nlp.ub[:25 * K].reshape(K, 25)
    np.testing.assert_array_equal(xl[0], xu[0])
    np.testing.assert_array_equal(xl[-1, 0:6], xu[-1, 0:6])
    assert (xl[-1, 10:13] < -1e19).all()  # final ω free
    assert nlp.q_goal @ nlp.q_start >= 0.0  # goal sign nearest the start
    feet_zl = xl[:, FEET].reshape(K, 4, 3)[:, :, 2]
    feet_zu = xu[:, FEET].reshape(K, 4, 3)[:, :, 2]
    assert nlp.contact.any() and (~nlp.contact).any()
    assert (feet_zl == 0.0).all()  # no foot below the ground
    assert (feet_zu[nlp.contact] == 0.0).all()  # feet in contact on it
    inner = ~nlp.contact[1:-1]  # (start and goal feet are fixed on the ground)
    assert inner.any() and (feet_zu[1:-1][inner] >= INF).all()  # swing feet free to lift
    assert (feet_zu[[0, -1]] == 0.0).all()
    ul = nlp.lb[25 * K:].reshape(K - 1, 4, 3)
    uu = nlp.ub[25 * K:].reshape(K - 1, 4, 3)
    swing = ~nlp.contact[:-1]
    assert (uu[swing] == 0).all() and (ul[swing] == 0).all()
    assert (ul[~swing][:, 2] == 0).all()
    assert np.isclose(uu.max(), scn.model.force_limit)


def checked(scn, result):
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, result))))
    return check_result(d)


@pytest.mark.slow
def test_small_solve_is_optimal_and_passes_check():
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot", "trot"],
                        goal=(1.3, 1.1, 0.42), goal_euler=(20.0, 0.0, 0.0))
    seen = []
    r = solve(scn, progress=lambda k, p, d: seen.append((k, p, d)))
    assert r.status == "optimal" and r.converged
    assert r.iterations == seen[-1][0] and len(seen) >= r.iterations
    assert r.max_violation <= 1e-6
    rep = checked(scn, r)
    assert rep.passed, rep.lines()
    np.testing.assert_allclose(r.x[-1, 0:3], [1.3, 1.1, 0.42], atol=1e-8)
    assert srbd.quat_angle(r.x[-1, 6:10], scn.final.quat) < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("case", ["turn_in_place", "light_robot_low_gravity", "pronk", "bound",
                                  "tilted_goal", "limited_memory", "zero_objective", "unit_q_constraint"])
def test_varied_scenarios_converge(case):
    opts = SolveOptions()
    if case == "turn_in_place":
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["trot", "trot"],
                            goal=(1.0, 1.0, 0.42), goal_euler=(90.0, 0, 0))
    elif case == "light_robot_low_gravity":
        model = {"mass": 12.0, "gravity": 3.71, "body_size": [0.6, 0.3, 0.1],
                 "inertia": {"xx": 0.1, "yy": 0.37, "zz": 0.45, "xy": 0, "xz": 0, "yz": 0},
                 "feet": {"lf_xy": [0.2, 0.1], "leg_height": 0.25, "lf_to_lh": 0.4, "lf_to_rf": 0.2}}
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["walk", "walk"],
                            start=(1, 1, 0.3), goal=(1.4, 1.2, 0.3), goal_euler=(-30, 0, 0), model=model)
    elif case == "pronk":
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["jump", "jump"],
                            goal=(1.8, 1.0, 0.42))
    elif case == "bound":
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["run", "run"],
                            goal=(2.5, 1.0, 0.42))
    elif case == "tilted_goal":
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["trot", "trot"],
                            goal=(1.2, 1.0, 0.40), goal_euler=(10.0, 8.0, -6.0))
    else:
        scn = make_scenario(total_time=2.0, cycle_period=1.0, gait_period=0.25, presets=["trot", "trot"],
                            goal=(1.5, 1.3, 0.42), goal_euler=(30.0, 0, 0))
        opts = {"limited_memory": SolveOptions(hessian="limited-memory", objective="zero"),
                "zero_objective": SolveOptions(objective="zero"),
                "unit_q_constraint": SolveOptions(unit_quaternion_constraint=True)}[case]
    r = solve(scn, opts)
    assert r.converged, r.message
    rep = checked(scn, r)
    assert rep.passed, rep.lines()


@pytest.mark.slow
def test_cancel_stops_the_solve():
    scn = make_scenario(total_time=4.0, cycle_period=1.0, gait_period=0.25, dt=0.01, presets=["trot"] * 4,
                        goal=(2.0, 1.5, 0.42), goal_euler=(60.0, 0, 0))
    stop = threading.Event()
    iters = []

    def progress(k, p, d):
        iters.append(k)
        if k == 3:
            stop.set()
    r = solve(scn, progress=progress, should_stop=stop.is_set)
    assert r.status == "cancelled" and not r.converged
    assert max(iters) == 3 and "Cancelled after 3 iterations" in r.message


@pytest.mark.slow
def test_feet_cannot_move_in_all_contact():
    # With every foot in contact throughout, no foot may slide, but the goal stance differs.
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.5, presets=["all C", "all C"],
                        goal=(1.1, 1.0, 0.40), goal_euler=(10.0, 0, 0))
    r = solve(scn)
    assert r.status == "infeasible"
    assert "no slip" in r.message


def test_gaits_without_a_possible_solution_are_refused_before_solving():
    with pytest.raises(InputError, match="no foot is ever in contact"):
        solve(make_scenario(presets=["all S", "all S"]))
    with pytest.raises(InputError, match="last gait slot"):
        solve(make_scenario(presets=["trot", "all S"]))


@pytest.mark.slow
def test_infeasible_gait_is_reported_with_the_violated_group():
    # Standing on the LF foot alone for a second: no force through that foot can hold the
    # body up without pushing it away, yet the robot must end where it started, at rest.
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05,
                        gait=["CCCC", "SSSS", "SSSS", "SSSS"], goal=(1.0, 1.0, 0.42))
    r = solve(scn, SolveOptions(max_iter=200))
    assert not r.converged
    assert r.status in ("infeasible", "max_iter", "failed")
    worst = max(r.violations, key=r.violations.get)
    assert r.violations[worst] > 1e-3
    assert worst.replace("_", " ") in r.message


def test_solve_options_validation():
    with pytest.raises(InputError, match="hessian"):
        SolveOptions(hessian="bfgs")
    with pytest.raises(InputError, match="transcription"):
        SolveOptions(transcription="trapezoid")
    with pytest.raises(InputError, match="max iterations"):
        SolveOptions(max_iter=-1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["jump", "walk", "run", "trot_run", "pace"])
def test_report_examples_solve_to_optimal_and_pass_check(name):
    from builders import EXAMPLES
    from quadruped_gui.files.scenario import load_scenario

    scn = load_scenario(EXAMPLES / f"{name}.json")
    r = solve(scn)
    assert r.status == "optimal", r.message
    rep = checked(scn, r)
    assert rep.passed, rep.lines()
    assert max(r.violations.values()) <= 1e-6


@pytest.mark.slow
def test_accurate_transcription_matches_rk4_and_passes_check_against_its_own_scheme():
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot", "trot"],
                        goal=(1.3, 1.1, 0.42), goal_euler=(20.0, 0.0, 0.0))
    euler = solve(scn)
    r = solve(scn, SolveOptions(transcription="accurate"))
    assert r.status == "optimal", r.message
    assert r.transcription == "accurate" and r.mid.shape == (scn.timing.n_knots - 1, 7)
    d = json.loads(json.dumps(result_to_dict(scn, r, SolveOptions(transcription="accurate"))))
    assert d["transcription"] == "accurate" and d["options"]["transcription"] == "accurate"
    rep = check_result(validate_result(d))
    assert rep.passed, rep.lines()
    assert rep.transcription == "accurate"
    # the target: ≤ 1 mm, 0.1° and 0.01 rad/s per step against fine RK4 (Euler is far off)
    assert rep.pos_defect.max() <= 1e-3 and rep.rot_defect_deg.max() <= 0.1 and rep.rate_defect.max() <= 0.01
    rep_e = checked(scn, euler)
    assert rep_e.pos_defect.max() > 10 * max(rep.pos_defect.max(), 1e-4)
    # checked against the other scheme, the same plan violates the dynamics
    d["transcription"] = "euler"
    wrong = check_result(validate_result(d))
    assert "dynamics" in wrong.violated
    # and a tampered midpoint is caught
    d["transcription"] = "accurate"
    d["mid"][3][4] += 0.01
    assert "dynamics" in check_result(validate_result(d)).violated


@pytest.mark.slow
def test_accurate_bound_between_standing_phases_converges_and_matches_rk4():
    # A bound (hind pair, flight, front pair) between two phases on all four feet: the
    # accurate plan converges and is physical.  (A bound that starts at rest on the hind
    # feet alone, the CoM 0.34 m ahead of them, has no such plan: BENCHMARKS.md.)
    scn = make_scenario(total_time=3.0, cycle_period=1.0, gait_period=0.25, dt=0.05,
                        presets=["all C", "run", "all C"], goal=(3.0, 1.0, 0.42), name="bound")
    opts = SolveOptions(transcription="accurate")
    r = solve(scn, opts)
    assert r.status == "optimal", r.message
    d = json.loads(json.dumps(result_to_dict(scn, r, opts)))
    rep = check_result(validate_result(d))
    assert rep.passed and rep.transcription == "accurate", rep.lines()
    assert rep.pos_defect.max() <= 1e-3 and rep.rot_defect_deg.max() <= 0.1 and rep.rate_defect.max() <= 0.01
    assert not scn.grid.knot_contacts()[20:40].all(axis=1).any()  # the middle second is a real bound


def test_accurate_solve_skips_inertia_correction_refactorisations(tmp_path):
    # With IPOPT's inertia test, the accurate jump refactorised the KKT matrix for an
    # inertia correction in 13 of its 32 iterations (47 factorisations); the inertia-free
    # curvature test takes one per iteration.  IPOPT's detailed log counts them.
    import re

    from builders import EXAMPLES
    from quadruped_gui.files.scenario import load_scenario

    scn = load_scenario(EXAMPLES / "jump.json")
    log = tmp_path / "ipopt.log"
    r = solve(scn, SolveOptions(transcription="accurate",
                                extra_ipopt={"output_file": str(log), "file_print_level": 7}))
    assert r.status == "optimal", r.message
    trials = [int(n) for n in re.findall(r"trial factorizations performed: (\d+)", log.read_text())]
    assert len(trials) >= r.iterations
    assert sum(trials) <= r.iterations + 2, trials


@pytest.mark.slow
def test_accurate_solve_keeps_the_barrier_parameter_off_the_bounds():
    # The adaptive barrier drove μ to 1e-10 early and the 180° turn then crept along the
    # bounds for 51 iterations; with μ ≥ 1e-8 it converges in 15 (BENCHMARKS.md).
    scn = make_scenario(total_time=3.0, cycle_period=1.0, gait_period=0.25, dt=0.05, presets=["trot"] * 3,
                        goal=(1.0, 1.0, 0.42), goal_euler=(180.0, 0.0, 0.0))
    r = solve(scn, SolveOptions(transcription="accurate"))
    assert r.status == "optimal", r.message
    assert r.iterations <= 25, r.iterations
    assert checked(scn, r).passed


def test_scaled_solves_and_long_euler_horizons_refine_the_kkt_solutions_only_when_the_residual_asks():
    # IPOPT refines every solution of the KKT system at least once by default.  With
    # the forces scaled, and above LONG_HORIZON_KNOTS on Euler, the solve leaves that
    # to the residual test (back-solves are a third to a half of the linear algebra,
    # BENCHMARKS.md).  Unscaled solves of shorter horizons, and those with the seed's
    # redundant unit-norm rows, keep IPOPT's default.
    from quadruped_gui.nlp.problem import LONG_HORIZON_KNOTS, ipopt_options

    long_, short = LONG_HORIZON_KNOTS + 1, LONG_HORIZON_KNOTS
    for tr in ("euler", "accurate"):
        for k in (short, long_):
            assert ipopt_options(SolveOptions(transcription=tr), k)["min_refinement_steps"] == 0
    unscaled = [SolveOptions(hessian="limited-memory"), SolveOptions(objective="zero"),
                SolveOptions(unit_quaternion_constraint=True)]  # (redundant rows: refined)
    for o in unscaled:
        assert ipopt_options(o, long_)["min_refinement_steps"] == 0
        assert "min_refinement_steps" not in ipopt_options(o, short)
    assert "min_refinement_steps" not in ipopt_options(SolveOptions(objective="zero", transcription="accurate"),
                                                       long_)
    as_written = ipopt_options(SolveOptions(), short, forces_scaled=False)  # (the reference benchmark's)
    assert "min_refinement_steps" not in as_written and "nlp_scaling_method" not in as_written
    # (IPOPT takes it: the long solves below run with it)


@pytest.mark.slow
def test_a_long_euler_horizon_keeps_the_barrier_parameter_off_the_bounds():
    # Above LONG_HORIZON_KNOTS the Euler solve gets the barrier floor too: a 5 s trot at
    # dt 0.01 (501 knots) took 34 iterations without it, 24 with (BENCHMARKS.md).
    from quadruped_gui.nlp.problem import LONG_HORIZON_KNOTS

    scn = make_scenario(total_time=5.0, cycle_period=1.0, gait_period=0.5, dt=0.01, presets=["trot"] * 5,
                        goal=(1.5, 1.0, 0.42))
    assert scn.timing.n_knots > LONG_HORIZON_KNOTS
    r = solve(scn)
    assert r.status == "optimal", r.message
    assert r.iterations <= 28, r.iterations
    assert checked(scn, r).passed


def test_ipopt_solves_for_the_forces_in_units_of_their_bound():
    # QuadrupedNLP.scaling: the forces and the friction rows (linear in them) by
    # 1/force_limit, nothing else; it follows the model's force limit
    from quadruped_gui import srbd as _srbd
    from quadruped_gui.nlp.groups import Friction
    from quadruped_gui.files.scenario import Scenario

    scn = make_scenario(presets=["trot", "trot"])
    for factor in (10.0, 4.0):
        model = _srbd.Model(**{**scn.model.__dict__, "force_limit_factor": factor})
        sc = Scenario(**{**scn.__dict__, "model": model})
        nlp = QuadrupedNLP(sc)
        xs, gs = nlp.scaling()
        u0 = nlp.lay.u(0)
        forces = np.zeros(nlp.n, bool)
        forces[u0:u0 + 12 * (nlp.K - 1)] = True
        np.testing.assert_array_equal(xs[forces], 1.0 / (factor * model.weight))
        np.testing.assert_array_equal(xs[~forces], 1.0)
        rows = np.zeros(nlp.m, bool)
        for off, g in zip(nlp.offsets, nlp.groups):
            if isinstance(g, Friction):
                rows[off:off + g.n] = True
        assert rows.any()
        np.testing.assert_array_equal(gs[rows], 1.0 / (factor * model.weight))
        np.testing.assert_array_equal(gs[~rows], 1.0)


def test_the_scaling_reaches_ipopt_and_a_wrong_length_is_refused():
    from quadruped_gui.nlp import ipopt_c
    from quadruped_gui.nlp.problem import _Probe

    p = ipopt_c.CProblem(1, 0, _Probe(), [-10.0], [10.0], [], [])
    with pytest.raises(ValueError, match="x_scaling: expected 1 values"):
        p.set_problem_scaling(1.0, np.ones(2), None)
    p.set_problem_scaling(1.0, np.array([0.5]), None)
    for k, v in (("print_level", 0), ("sb", "yes"), ("nlp_scaling_method", "user-scaling")):
        p.add_option(k, v)
    x, info = p.solve(np.array([0.0]))
    assert info["status"] == 0 and abs(x[0] - 1.0) < 1e-8  # the unscaled optimum


@pytest.mark.slow
def test_pace_converges_in_far_fewer_iterations_with_the_forces_scaled():
    # forces in newtons: 56 to 63 iterations (BENCHMARKS.md, "Compiled kernels"); in
    # units of their bound: 24
    from builders import EXAMPLES
    from quadruped_gui.files.scenario import load_scenario

    scn = load_scenario(EXAMPLES / "pace.json")
    r = solve(scn)
    assert r.status == "optimal", r.message
    assert r.iterations <= 35, r.iterations
    assert checked(scn, r).passed
    unscaled = solve(scn, SolveOptions(extra_ipopt={"nlp_scaling_method": "gradient-based"}))
    assert unscaled.status == "optimal" and abs(unscaled.objective - r.objective) < 1e-6


def test_the_scaling_is_used_with_the_exact_hessian_and_the_regularised_objective_only():
    from quadruped_gui.nlp.problem import ipopt_options, scaled

    assert scaled(SolveOptions()) and ipopt_options(SolveOptions(), 41)["nlp_scaling_method"] == "user-scaling"
    for o in (SolveOptions(hessian="limited-memory"), SolveOptions(objective="zero")):
        assert not scaled(o) and "nlp_scaling_method" not in ipopt_options(o, 41)
