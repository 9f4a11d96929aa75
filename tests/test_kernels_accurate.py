"""The compiled kernel of the accurate transcription's dynamics gives its numpy reference's
numbers (tests/reference_blocks.py).

The accurate dynamics' per-leg blocks are declared only at the steps where the leg
pushes; the kernel computes them at every step and its scatter plan holds −1 where
they are not declared.  Both are checked against finite differences in test_trajopt;
here the kernel's values are compared with the reference's on the examples, whose gaits
leave legs in swing at many steps.
"""
import json

import numpy as np
import pytest

from quadruped_gui.verify.check import check_result
from quadruped_gui.nlp import kernels
from quadruped_gui.nlp.accurate import AccurateDynamics
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from quadruped_gui.files.results import result_to_dict, validate_result
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.srbd import W
from quadruped_gui.trajopt import solve

from builders import EXAMPLES, make_scenario
from reference_blocks import numpy_groups, reference
from test_kernels import _assert_same, _both

ACCURATE = SolveOptions(transcription="accurate")


def _accurate(scn, options=ACCURATE):
    nlp = QuadrupedNLP(scn, options)
    assert isinstance(nlp.groups[0], AccurateDynamics) and nlp.groups[0].has_kernels
    return nlp


def _point(nlp, seed, omega=None, swing_at_bounds=False):
    """A perturbed start (forces of realistic size, midpoint rates as the knots') and multipliers."""
    rng = np.random.default_rng(seed)
    z = nlp.initial_guess() + 0.1 * rng.standard_normal(nlp.n)
    z[nlp.lay.n_x:nlp.lay.n_xu] *= 100.0
    if omega is not None:
        xs = z[:nlp.lay.n_x].reshape(nlp.K, -1)
        xs[:, W] = omega * rng.standard_normal((nlp.K, 3))
        ys = nlp.lay.split_mid(z)
        ys[:, 4:7] = omega * rng.standard_normal((nlp.K - 1, 3))
    if swing_at_bounds:  # the fixed variables (swing forces, start, goal) at their values, as IPOPT holds them
        fixed = nlp.lb == nlp.ub
        z[fixed] = nlp.lb[fixed]
    return z, rng.standard_normal(nlp.m)


def _swinging_steps(nlp):
    """(step, leg) pairs of the dynamics' steps where a leg does not push."""
    return np.argwhere(~nlp.contact[:-1])


@pytest.mark.parametrize("example", ["jump", "pace", "run", "trot_run", "walk"])
@pytest.mark.parametrize("swing_at_bounds", [False, True], ids=["perturbed", "fixed-at-bounds"])
def test_accurate_kernel_matches_numpy_blocks_on_the_examples(example, swing_at_bounds):
    nlp = _accurate(load_scenario(EXAMPLES / f"{example}.json"))
    assert len(_swinging_steps(nlp)) > 0  # every example has legs in swing at some steps
    z, lam = _point(nlp, 0, swing_at_bounds=swing_at_bounds)
    _assert_same(*_both(nlp, z, lam, 0.7))


@pytest.mark.parametrize("omega", [0.0, 1e-3, 2.0, 60.0])
def test_accurate_kernel_matches_numpy_blocks_on_both_sides_of_the_series(omega):
    # |½ ψ dt| below 0.1 takes the series of sin θ / θ, above it the closed forms
    scn = make_scenario(goal_euler=(40.0, 10.0, -5.0), dt=0.05, presets=["trot", "pace"])
    nlp = _accurate(scn)
    z, lam = _point(nlp, 1, omega)
    _assert_same(*_both(nlp, z, lam, 1.3))


def test_accurate_kernel_where_a_leg_never_pushes():
    # LF in the air throughout: its blocks have no position at all, its plan columns are all −1
    nlp = _accurate(make_scenario(gait=["SSSS", "CCCC", "CCCC", "CSCC"]))
    g = nlp.groups[0]
    assert len(g.block_steps["w/f0"]) == 0 and len(g.block_steps["w/f1"]) == g.N
    z, lam = _point(nlp, 5, 2.0)
    _assert_same(*_both(nlp, z, lam, 0.3))


def test_accurate_kernel_with_unit_norm_rows_and_the_zero_objective():
    # the unit-norm rows keep their numpy blocks, added into the same buffers
    nlp = _accurate(make_scenario(goal_euler=(20.0, 0.0, 0.0)),
                    SolveOptions(transcription="accurate", objective="zero", unit_quaternion_constraint=True))
    assert any(not g.has_kernels and not g.constant_jacobian for g in nlp.groups)
    z, lam = _point(nlp, 2, 3.0)
    _assert_same(*_both(nlp, z, lam, 0.4))


def test_the_group_values_alone_match():
    # the group's own methods, not only the assembled arrays (a wrong row order could
    # hide in a sum): values row by row
    nlp = _accurate(load_scenario(EXAMPLES / "walk.json"))
    g = nlp.groups[0]
    z, _ = _point(nlp, 3)
    xs, us = nlp.lay.split(z)
    ys = nlp.lay.split_mid(z)
    out = np.full(g.n, np.nan)
    g.fill_values(xs, us, ys, out)
    ref = reference(g).values(xs, us, ys)
    assert np.abs(out - ref).max() <= 1e-13 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("which", ["jac", "hess"])
def test_the_accurate_plan_leaves_out_exactly_the_swinging_legs_blocks(which):
    nlp = _accurate(load_scenario(EXAMPLES / "trot_run.json"))
    g = nlp.groups[0]
    blocks = getattr(g, which)
    pos = (nlp._jac_plan if which == "jac" else nlp._hess_plan)[0][1]
    assert pos.shape == (g.N, sum(len(b.pi) for b in blocks.values()))
    # every declared entry once, at its own place; nothing else
    present = pos[pos >= 0]
    assert present.size == sum(len(b.rows0) * len(b.pi) for b in blocks.values())
    assert (pos >= -1).all()
    if which == "jac":
        assert len(np.unique(present)) == present.size
    # the −1 entries are the per-leg blocks' columns at the steps where the leg does not push
    col = 0
    partial = 0
    for name, b in blocks.items():
        cols = pos[:, col:col + len(b.pi)]
        if name in g.block_steps:
            partial += 1
            leg = int(name[-1])
            pushes = nlp.contact[:-1, leg]
            assert (cols[pushes] >= 0).all() and (cols[~pushes] == -1).all(), name
        else:
            assert (cols >= 0).all(), name
        col += len(b.pi)
    assert partial == (16 if which == "jac" else 36)
    assert (pos == -1).any()


def test_a_plan_of_another_width_is_refused_not_written_past():
    nlp = _accurate(make_scenario())
    dyn = nlp.groups[0]
    z = nlp.initial_guess()
    xs, us = nlp.lay.split(z)
    ys = nlp.lay.split_mid(z)
    pj, ph = nlp._jac_plan[0][1], nlp._hess_plan[0][1]
    lam = np.zeros(dyn.n)
    # a plan narrower or wider than the kernel's entries: its group's declared blocks
    # changed without it; fewer knots than the steps, or wider than its scratch: the plan
    for bad, why in ((pj[:, :-1].copy(), "declared blocks"), (pj[:-1].copy(), "wrong shape"),
                     (ph.copy(), "declared blocks")):
        with pytest.raises(ValueError, match=why):
            dyn.add_jacobian(xs, us, ys, bad, np.zeros(nlp.jac.nnz))
    for bad, why in ((ph[:, :-1].copy(), "declared blocks"), (ph[:-1].copy(), "wrong shape"),
                     (pj.copy(), "declared blocks")):
        with pytest.raises(ValueError, match=why):
            dyn.add_hessian(xs, us, ys, lam, bad, np.zeros(nlp.hess.nnz))


def test_scatter_plan_refuses_steps_that_do_not_fit_a_block():
    nlp = _accurate(load_scenario(EXAMPLES / "run.json"))
    g = nlp.groups[0]
    steps = dict(g.block_steps)
    steps["p/f0"] = steps["p/f0"][:-1]
    with pytest.raises(ValueError, match="p/f0"):
        kernels.scatter_plan(g.jac, nlp.jac.inverse, 0, steps)
    with pytest.raises(ValueError, match="number of positions"):  # per-leg blocks taken for full ones
        kernels.scatter_plan(g.jac, nlp.jac.inverse, 0, {})


def _checked(scn, r):
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r, ACCURATE))))
    return check_result(d)


@pytest.mark.slow
@pytest.mark.parametrize("example", ["jump", "walk"])
def test_an_accurate_solve_with_the_kernel_converges_as_with_the_numpy_reference(example):
    scn = load_scenario(EXAMPLES / f"{example}.json")
    with numpy_groups():
        assert not QuadrupedNLP(scn, ACCURATE).groups[0].has_kernels
        slow = solve(scn, ACCURATE)
    assert QuadrupedNLP(scn, ACCURATE).groups[0].has_kernels
    fast = solve(scn, ACCURATE)
    assert slow.status == fast.status == "optimal", (slow.message, fast.message)
    # the same numbers but for the last bits: IPOPT's path can differ by rounding (a
    # few iterations, BENCHMARKS "Compiled kernels"), not more
    assert abs(fast.iterations - slow.iterations) <= max(3, slow.iterations // 10), (fast.iterations, slow.iterations)
    assert abs(fast.objective - slow.objective) <= 1e-6 * max(1.0, abs(slow.objective))
    rep = _checked(scn, fast)
    assert rep.passed and rep.transcription == "accurate", rep.lines()
