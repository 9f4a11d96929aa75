"""Warm starts (plan and multiplier mapping), IPOPT's C interface, the linear-solver choice."""
import json

import numpy as np
import pytest

from builders import EXAMPLES, make_scenario
from quadruped_gui import cli, srbd
from quadruped_gui.nlp import warmstart
from quadruped_gui.verify.check import check_result
from quadruped_gui.errors import InputError
from quadruped_gui.nlp import ipopt_c
from quadruped_gui.files.results import result_to_dict, validate_result
from quadruped_gui.files.scenario import load_scenario, scenario_from_dict
from quadruped_gui.srbd import FEET, N_LEGS
from quadruped_gui.trajopt import (QuadrupedNLP, SolveOptions, check_linear_solver, linear_solver_available, solve)


def _plan(scn):
    """A plan that is not a straight line: the initial guess, bent."""
    nlp = QuadrupedNLP(scn)
    xs, us = nlp.lay.split(nlp.initial_guess().copy())
    t = scn.timing.times
    xs[:, 2] += 0.05 * np.sin(np.pi * t / t[-1])
    xs[:, 10:13] += 0.3 * np.cos(np.pi * t / t[-1])[:, None]
    us[:, 0::3] += 5.0 * np.sin(3 * t[:-1])[:, None] * nlp.contact[:-1]
    return nlp, xs.copy(), us.copy()


def test_same_timing_maps_to_the_identity():
    scn = make_scenario(presets=["trot", "trot"], goal_euler=(30.0, 0, 0))
    nlp, xs, us = _plan(scn)
    t = scn.timing.times
    x, u = warmstart.map_plan(t, xs, us, t, nlp.contact, scn.model.weight, contact_old=nlp.contact)
    np.testing.assert_array_equal(x, xs)
    np.testing.assert_array_equal(u, us)
    rows = np.arange(10) % 3
    s = np.linspace(0.0, 1.0, 10)
    vals = np.random.default_rng(0).standard_normal(10)
    np.testing.assert_array_equal(warmstart.map_rows(rows, s, vals, rows, s), vals)


def test_changed_timing_keeps_the_plan_on_the_new_knots():
    old = make_scenario(total_time=1.0, dt=0.05, presets=["trot", "trot"], goal_euler=(40.0, 0, 0))
    new = make_scenario(total_time=2.0, cycle_period=0.5, dt=0.05, presets=["trot"] * 4, goal_euler=(40.0, 0, 0))
    nlp_old, xs, us = _plan(old)
    nlp_new = QuadrupedNLP(new)
    t_old, t_new = old.timing.times, new.timing.times
    x, u = warmstart.map_plan(t_old, xs, us, t_new, nlp_new.contact, new.model.weight)
    assert x.shape == (nlp_new.K, 25) and u.shape == (nlp_new.K - 1, 12)
    # the same fraction of the motion: knot 2k of the new plan is knot k of the old one
    s_old, s_new = t_old / t_old[-1], t_new / t_new[-1]
    np.testing.assert_allclose(s_new[::2], s_old)
    np.testing.assert_allclose(x[::2, 0:3], xs[:, 0:3], atol=1e-12)
    np.testing.assert_allclose(x[::2, 6:10], xs[:, 6:10], atol=1e-12)
    # twice the time: half the velocities
    np.testing.assert_allclose(x[::2, 3:6], 0.5 * xs[:, 3:6], atol=1e-12)
    np.testing.assert_allclose(x[::2, 10:13], 0.5 * xs[:, 10:13], atol=1e-12)
    # midway: positions halfway, quaternions by slerp (unit, halfway in angle)
    np.testing.assert_allclose(x[1::2, 0:3], 0.5 * (xs[:-1, 0:3] + xs[1:, 0:3]), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(x[:, 6:10], axis=1), 1.0, atol=1e-12)
    a = srbd.quat_angle(x[1::2, 6:10], xs[:-1, 6:10])
    b = srbd.quat_angle(x[1::2, 6:10], xs[1:, 6:10])
    np.testing.assert_allclose(a, b, atol=1e-9)
    # contacts of the new grid: feet on the ground and still, no swing force
    feet = x[:, FEET].reshape(-1, N_LEGS, 3)
    c = nlp_new.contact
    assert (feet[c][:, 2] == 0.0).all() and (feet[~c][:, 2] >= 0.0).all()
    still = c[:-1] & c[1:]
    assert still.any()
    np.testing.assert_array_equal(feet[:-1][still], feet[1:][still])
    f = u.reshape(-1, N_LEGS, 3)
    assert (f[~c[:-1]] == 0.0).all() and (f[c[:-1]][:, 2] > 0.0).all()


def test_changed_grid_cell_gets_weight_and_loses_force():
    scn = make_scenario(presets=["trot", "trot"])
    nlp, xs, us = _plan(scn)
    rows = scn.grid.to_strings()
    flipped = ["C" * len(rows[0])] + rows[1:]  # LF in contact everywhere
    d = json.loads(json.dumps(scn.to_dict()))
    d["gait"] = flipped
    new = QuadrupedNLP(scenario_from_dict(d))
    t = scn.timing.times
    x, u = warmstart.map_plan(t, xs, us, t, new.contact, scn.model.weight, contact_old=nlp.contact)
    f = u.reshape(-1, N_LEGS, 3)
    gained = new.contact[:-1, 0] & ~nlp.contact[:-1, 0]
    assert gained.any() and (f[gained, 0, 2] > 0.0).all()
    feet = x[:, FEET].reshape(-1, N_LEGS, 3)
    assert np.ptp(feet[:, 0, 0]) == 0.0 and (feet[:, 0, 2] == 0.0).all()  # LF never moves
    np.testing.assert_array_equal(x[:, FEET][:, 3:], xs[:, FEET][:, 3:])  # other legs untouched


def test_rows_map_per_key_and_unknown_keys_get_zero():
    keys_old = np.array([0, 1, 0, 1])
    s_old = np.array([0.0, 0.0, 1.0, 1.0])
    vals = np.array([1.0, 10.0, 3.0, 30.0])
    keys_new = np.array([0, 1, 2, 0])
    s_new = np.array([0.5, 0.25, 0.5, 1.0])
    np.testing.assert_allclose(warmstart.map_rows(keys_old, s_old, vals, keys_new, s_new), [2.0, 15.0, 0.0, 3.0])


def test_bound_multipliers_vanish_where_the_new_problem_has_no_bound():
    scn = make_scenario()
    nlp = QuadrupedNLP(scn)
    t = scn.timing.times
    z = np.abs(np.random.default_rng(2).standard_normal(nlp.n))
    out = warmstart.map_bound_multipliers(t, z, t, nlp.lb)
    finite = np.abs(nlp.lb) < 1e19
    np.testing.assert_array_equal(out[finite], z[finite])
    assert (out[~finite] == 0.0).all()


@pytest.mark.slow
def test_multipliers_round_trip_through_the_result_file():
    scn = make_scenario(presets=["trot", "trot"], goal=(1.2, 1.0, 0.42))
    r = solve(scn)
    assert r.converged and r.multipliers is not None
    assert sum(len(v) for v in r.multipliers["constraints"].values()) == r.n_constraints
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r))))
    m = d["multipliers_arrays"]
    for name, v in r.multipliers["constraints"].items():
        np.testing.assert_array_equal(m["constraints"][name], v)
    np.testing.assert_array_equal(m["lower"], r.multipliers["lower"])
    np.testing.assert_array_equal(m["upper"], r.multipliers["upper"])
    nlp = QuadrupedNLP(scn)
    a, b = warmstart.prepare(r, nlp), warmstart.prepare(d, nlp)
    np.testing.assert_array_equal(a.lam, b.lam)
    np.testing.assert_array_equal(a.z, b.z)
    np.testing.assert_array_equal(a.z, np.concatenate([r.x.ravel(), r.u.ravel()]))
    bad = result_to_dict(scn, r)
    bad["multipliers"]["lower"] = bad["multipliers"]["lower"][:-1]
    with pytest.raises(InputError, match="multipliers.lower"):
        validate_result(json.loads(json.dumps(bad)))


def _moved(path, dx=0.1):
    d = json.loads(path.read_text())
    d["final"]["position"][0] += dx
    return scenario_from_dict(d)


@pytest.mark.slow
def test_warm_solve_after_moving_the_goal_converges_in_fewer_iterations_and_passes_check(tmp_path):
    scn = load_scenario(EXAMPLES / "jump.json")
    base = solve(scn)
    path = tmp_path / "jump.result.json"
    path.write_text(json.dumps(result_to_dict(scn, base)))
    moved = _moved(EXAMPLES / "jump.json")
    cold = solve(moved)
    warm = solve(moved, warm_start=json.loads(path.read_text()))
    assert cold.status == warm.status == "optimal"
    assert warm.iterations < cold.iterations
    rep = check_result(validate_result(json.loads(json.dumps(result_to_dict(moved, warm)))))
    assert rep.passed, rep.lines()
    assert abs(warm.objective - cold.objective) < 1e-6 * max(1.0, abs(cold.objective))


@pytest.mark.slow
def test_warm_solve_onto_other_knots_converges(tmp_path):
    old = make_scenario(total_time=1.0, dt=0.05, presets=["trot", "trot"], goal=(1.3, 1.1, 0.42))
    new = make_scenario(total_time=1.0, dt=0.025, presets=["trot", "trot"], goal=(1.3, 1.1, 0.42))
    base = solve(old)
    nlp = QuadrupedNLP(new)
    start = warmstart.prepare(base, nlp)
    assert not start.has_multipliers  # the rows moved in time: the plan alone
    mapped = warmstart.prepare(base, nlp, map_multipliers=True)
    assert mapped.has_multipliers and len(mapped.lam) == nlp.m and len(mapped.z_l) == nlp.n
    np.testing.assert_array_equal(mapped.z, start.z)
    # the mapped plan is much closer to feasible than the cold initial guess (what is left
    # is the ω step at the new midpoints, evaluated at interpolated states)
    mapped = max(nlp.violations(np.clip(start.z, nlp.lb, nlp.ub)).values())
    guess = max(nlp.violations(nlp.initial_guess()).values())
    assert mapped < 0.25 * guess
    warm = solve(new, warm_start=base)
    assert warm.status == "optimal"
    assert check_result(validate_result(json.loads(json.dumps(result_to_dict(new, warm))))).passed


def _one_cell(d: dict) -> dict:
    """``d`` with the middle slot of the grid's first row (LF) flipped, as bench_warmstart."""
    rows = scenario_from_dict(d).grid.to_strings()
    r = list(rows[0])
    r[len(r) // 2] = "S" if r[len(r) // 2] == "C" else "C"
    e = json.loads(json.dumps(d))
    e.pop("presets", None)
    e["gait"] = ["".join(r)] + rows[1:]
    return e


@pytest.mark.slow
def test_after_a_grid_edit_the_warm_start_is_the_plan_alone_and_beats_the_mapped_multipliers():
    d = json.loads((EXAMPLES / "walk.json").read_text())
    base_scn = scenario_from_dict(d)
    base = solve(base_scn)
    scn = scenario_from_dict(_one_cell(d))
    nlp = QuadrupedNLP(scn)
    assert not np.array_equal(nlp.contact, base.contact)
    assert not warmstart.prepare(base, nlp).has_multipliers
    warm = solve(scn, warm_start=base)
    mapped = solve(scn, warm_start=warmstart.prepare(base, nlp, map_multipliers=True))
    assert warm.status == mapped.status == "optimal"
    assert warm.iterations < 0.75 * mapped.iterations  # 16 against 32 when measured
    assert check_result(validate_result(json.loads(json.dumps(result_to_dict(scn, warm))))).passed
    # an edit that keeps the rows (the goal moved) keeps the multipliers
    assert warmstart.prepare(base, QuadrupedNLP(_moved(EXAMPLES / "walk.json"))).has_multipliers


@pytest.mark.slow
def test_cli_warm_start(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert cli.main(["solve", str(EXAMPLES / "jump.json"), "--quiet", "--out", str(out)]) == 0
    moved = tmp_path / "moved.json"
    d = json.loads((EXAMPLES / "jump.json").read_text())
    d["final"]["position"][0] += 0.1
    moved.write_text(json.dumps(d))
    capsys.readouterr()
    assert cli.main(["solve", str(moved), "--quiet", "--warm-start", str(out)]) == 0
    assert "warm start from" in capsys.readouterr().out
    assert cli.main(["solve", str(moved), "--warm-start", str(tmp_path / "missing.json")]) == 2
    assert "no such result file" in capsys.readouterr().err


def test_cli_warm_start_onto_another_objective_says_a_cold_solve_is_usually_faster(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert cli.main(["solve", str(EXAMPLES / "run.json"), "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    assert cli.main(["solve", str(EXAMPLES / "run.json"), "--quiet", "--objective", "zero",
                     "--warm-start", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "solved for the regularised objective" in printed and "cold solve" in printed
    # the same objective: no note
    assert cli.main(["solve", str(EXAMPLES / "run.json"), "--quiet", "--warm-start", str(out)]) == 0
    assert "objective" not in capsys.readouterr().out


@pytest.mark.slow
def test_c_interface_solves_as_cyipopt_does(monkeypatch):
    assert ipopt_c.available()
    scn = load_scenario(EXAMPLES / "run.json")
    a = solve(scn)
    monkeypatch.setattr(ipopt_c, "available", lambda: False)
    b = solve(scn)
    assert a.status == b.status == "optimal"
    assert a.iterations == b.iterations
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.multipliers["lower"], b.multipliers["lower"], atol=1e-6)


def test_c_interface_reraises_a_callback_error():
    class Boom(Exception):
        pass

    from quadruped_gui.nlp.problem import _Probe

    class Bad(_Probe):
        def hessian(self, x, lam, obj_factor):
            raise Boom("in the Hessian")

    p = ipopt_c.CProblem(1, 0, Bad(), [-10.0], [10.0], [], [])
    p.add_option("print_level", 0)
    p.add_option("sb", "yes")
    with pytest.raises(Boom, match="in the Hessian"):
        p.solve(np.array([0.0]))
    with pytest.raises(ValueError, match="no_such_option"):
        p.add_option("no_such_option", 1)


def test_declared_zeros_are_only_the_known_structural_ones():
    scn = make_scenario(presets=["trot", "trot"], goal_euler=(25.0, 5.0, -3.0))
    nlp = QuadrupedNLP(scn)
    assert (nlp.reg.h_vals != 0.0).all()  # no zero-weight couplings in the regulariser
    assert len(QuadrupedNLP(scn, SolveOptions(objective="zero")).reg.h_rows) == 0
    rng = np.random.default_rng(3)
    z = nlp.initial_guess() + 0.1 * rng.standard_normal(nlp.n)
    # Hessian: only the zero diagonals of the skew (cross-product) blocks, 2 × 4 legs × 3 per step
    assert np.count_nonzero(nlp.hessian(z, rng.standard_normal(nlp.m), 1.0) == 0.0) == 24 * (nlp.K - 1)
    # Jacobian: only the zeros of the constant friction and goal matrices
    fric, final = nlp.groups[3], nlp.groups[1]
    expected = np.count_nonzero(fric.M == 0.0) * len(fric.k) + np.count_nonzero(final.M == 0.0)
    assert np.count_nonzero(nlp.jacobian(z) == 0.0) == expected


def test_linear_solver_choice():
    assert linear_solver_available("mumps")
    check_linear_solver("mumps")
    with pytest.raises(InputError, match="linear solver"):
        SolveOptions(linear_solver="nonsense")
    with pytest.raises(InputError, match="solver.linear_solver"):
        d = json.loads((EXAMPLES / "jump.json").read_text())
        d["solver"] = {"linear_solver": "ma99"}
        scenario_from_dict(d)


def test_missing_linear_solver_is_refused_with_a_message(tmp_path, capsys):
    missing = [name for name in ("spral", "ma57", "ma27", "pardiso") if not linear_solver_available(name)]
    if not missing:
        pytest.skip("every optional linear solver is installed here")
    name = missing[0]
    with pytest.raises(InputError, match=f"linear solver '{name}' is not available"):
        solve(make_scenario(), SolveOptions(linear_solver=name))
    assert cli.main(["solve", str(EXAMPLES / "jump.json"), "--linear-solver", name]) == 2
    err = capsys.readouterr().err
    assert f"linear solver '{name}' is not available" in err and "mumps" in err
    d = json.loads((EXAMPLES / "jump.json").read_text())
    d["solver"] = {"linear_solver": name}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(d))
    assert cli.main(["solve", str(path)]) == 2


@pytest.mark.slow
def test_unchanged_problem_restarts_at_its_optimum():
    scn = make_scenario(presets=["trot", "trot"], goal=(1.2, 1.05, 0.42), goal_euler=(15.0, 0, 0))
    base = solve(scn)
    start = warmstart.prepare(base, QuadrupedNLP(scn))
    np.testing.assert_array_equal(start.z, np.concatenate([base.x.ravel(), base.u.ravel()]))
    warm = solve(scn, warm_start=base)
    assert warm.status == "optimal" and warm.iterations <= 3 < base.iterations


def test_lift_touches_only_idle_contact_forces():
    scn = make_scenario(presets=["trot", "trot"])
    nlp, xs, us = _plan(scn)
    u = us.copy()
    f = u.reshape(-1, N_LEGS, 3)
    c = nlp.contact[:-1]
    k, i = np.argwhere(c)[3]
    f[k, i, 2] = 0.0
    warmstart.lift_weak_forces(u, nlp.contact, scn.model.weight)
    assert f[k, i, 2] > 0.0
    f[k, i, 2] = 0.0
    g = us.reshape(-1, N_LEGS, 3).copy()
    g[k, i, 2] = 0.0
    np.testing.assert_array_equal(f, g)  # nothing else moved


@pytest.mark.slow
def test_warm_start_with_the_accurate_transcription(tmp_path):
    scn = make_scenario(presets=["trot", "trot"], goal=(1.2, 1.0, 0.42))
    opts = SolveOptions(transcription="accurate")
    base = solve(scn, opts)
    assert base.converged and base.mid is not None
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, base))))
    assert len(d["multipliers_arrays"]["lower"]) == base.n_variables
    moved = make_scenario(presets=["trot", "trot"], goal=(1.25, 1.0, 0.42))
    cold = solve(moved, opts)
    warm = solve(moved, opts, warm_start=d)
    assert warm.status == "optimal" and warm.iterations < cold.iterations
    euler = solve(moved, warm_start=d)  # an accurate plan as the start of an Euler solve
    assert euler.status == "optimal"


def test_onto_the_other_transcription_the_warm_start_is_the_plan_alone_and_beats_the_kept_multipliers():
    # The accurate transcription's dynamics rows are not the Euler ones: multipliers kept
    # across the change cost iterations (run: 24 against 11 when measured; cold 16).
    scn = load_scenario(EXAMPLES / "run.json")
    base = solve(scn)  # Euler
    accurate = SolveOptions(transcription="accurate")
    nlp = QuadrupedNLP(scn, accurate)
    assert np.array_equal(nlp.contact, base.contact)  # same knots and contacts: only the rows differ
    assert not warmstart.prepare(base, nlp).has_multipliers
    assert warmstart.prepare(base, QuadrupedNLP(scn)).has_multipliers  # the same transcription keeps them
    warm = solve(scn, accurate, warm_start=base)
    mapped = solve(scn, accurate, warm_start=warmstart.prepare(base, nlp, map_multipliers=True))
    assert warm.status == mapped.status == "optimal"
    assert warm.iterations < 0.75 * mapped.iterations
    assert check_result(validate_result(json.loads(json.dumps(result_to_dict(scn, warm))))).passed


def _friction(path, mu):
    d = json.loads(path.read_text())
    d["model"] = {**d.get("model", {}), "friction": mu}
    return scenario_from_dict(d)


def test_where_the_plan_leaves_the_new_friction_pyramids_the_warm_start_is_the_plan_alone():
    # Same rows, but a lower μ puts the old optimum's forces outside the new pyramids:
    # kept multipliers (with the barrier at 1e-9) hold those rows at their bounds.
    path = EXAMPLES / "trot_run.json"
    base = solve(load_scenario(path))
    scn = _friction(path, 0.7)
    nlp = QuadrupedNLP(scn)
    assert np.array_equal(nlp.contact, base.contact)
    plan = warmstart.prepare(base, nlp)
    assert not plan.has_multipliers
    assert warmstart.friction_violation(nlp, plan.z) > 1.0  # newtons outside a pyramid
    warm = solve(scn, warm_start=base)
    kept = solve(scn, warm_start=warmstart.prepare(base, nlp, map_multipliers=True))
    assert warm.status == kept.status == "optimal"
    assert warm.iterations < 0.75 * kept.iterations  # 26 against 86 when measured (with the kernels)
    assert check_result(validate_result(json.loads(json.dumps(result_to_dict(scn, warm))))).passed
    # a higher μ leaves the plan inside the pyramids: the multipliers come along; so do
    # they after a shorter leg, whose feet leave the kinematic boxes (they helped there)
    assert warmstart.prepare(base, QuadrupedNLP(_friction(path, 1.3))).has_multipliers
    d = json.loads(path.read_text())
    d["model"] = {**d.get("model", {}), "feet": {"leg_height": 0.9 * srbd.Model().leg_height}}
    shorter = QuadrupedNLP(scenario_from_dict(d))
    assert warmstart.prepare(base, shorter).has_multipliers


def _fresh_library(monkeypatch, value):
    """Make ipopt_c look up its library again, with QUADRUPED_GUI_IPOPT_LIBRARY = value."""
    if value is None:
        monkeypatch.delenv(ipopt_c.LIBRARY_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(ipopt_c.LIBRARY_VARIABLE, str(value))
    monkeypatch.setattr(ipopt_c, "_LIB", None)
    monkeypatch.setattr(ipopt_c, "_LIB_TRIED", False)
    monkeypatch.setattr(ipopt_c, "_LIB_ERROR", None)


@pytest.mark.parametrize("kind", ["missing", "not a library", "not ipopt"])
def test_a_user_ipopt_library_that_cannot_be_used_is_an_error_naming_the_variable(monkeypatch, tmp_path, kind):
    from quadruped_gui.errors import InputError

    if kind == "missing":
        path, why = tmp_path / "libipopt.so", "no such file"
    elif kind == "not a library":
        path, why = tmp_path / "libipopt.so", "cannot be loaded"
        path.write_text("not a shared library")
    else:  # a real shared library without IPOPT's C interface: Python's own _ctypes
        import _ctypes

        path, why = _ctypes.__file__, "not IPOPT's C library"
    _fresh_library(monkeypatch, path)
    scn = make_scenario(presets=["trot", "trot"])
    with pytest.raises(InputError, match=f"QUADRUPED_GUI_IPOPT_LIBRARY={path}: .*{why}.*unset it"):
        solve(scn)
    monkeypatch.undo()  # the next test finds the wheel's library again
    ipopt_c._LIB, ipopt_c._LIB_TRIED, ipopt_c._LIB_ERROR = None, False, None


def test_a_user_ipopt_library_is_the_one_used(monkeypatch):
    wheel = ipopt_c.library_path()
    _fresh_library(monkeypatch, wheel)  # the wheel's own library, named explicitly
    assert ipopt_c.user_library() == wheel and ipopt_c.available()
    r = solve(make_scenario(presets=["trot", "trot"]))
    assert r.status == "optimal", r.message
    monkeypatch.undo()
    ipopt_c._LIB, ipopt_c._LIB_TRIED, ipopt_c._LIB_ERROR = None, False, None


def test_cli_names_a_bad_ipopt_library(tmp_path):
    import subprocess
    import sys

    from builders import ROOT

    env = {**__import__("os").environ, "QUADRUPED_GUI_IPOPT_LIBRARY": str(tmp_path / "nope.so")}
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(EXAMPLES / "jump.json"), "--quiet"],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "QUADRUPED_GUI_IPOPT_LIBRARY=" in p.stderr and "no such file" in p.stderr
    assert "Traceback" not in p.stderr
