"""The compiled kernels (nlp/kernels.py), the one definition the solver runs of the dynamics,
the foot boxes and the terrain's terms, give their numpy reference's numbers
(tests/reference_blocks.py).

Both are checked against finite differences in test_trajopt; here every value the kernels
add to IPOPT's buffers is compared with the reference's, on the examples and on points
that reach both branches of the exponential step's series (the accurate transcription's
kernel: test_kernels_accurate); and how a process compiles them.
"""
import numpy as np
import pytest

from quadruped_gui.nlp import kernels
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.srbd import W

from builders import EXAMPLES, make_scenario

from reference_blocks import numpy_arrays, numpy_terrain


def _both(nlp, z, lam, sigma):
    """(constraints, Jacobian values, Hessian values) by the kernels and by the numpy reference."""
    fast = (nlp.constraints(z), nlp.jacobian(z), nlp.hessian(z, lam, sigma))
    return fast, numpy_arrays(nlp, z, lam, sigma)


def _assert_same(fast, slow):
    for a, b, what in zip(fast, slow, ("constraints", "Jacobian", "Hessian")):
        assert a.shape == b.shape, what
        scale = max(1.0, np.abs(b).max())
        assert np.abs(a - b).max() <= 1e-13 * scale, f"{what}: off by {np.abs(a - b).max():.3g}"


def _point(nlp, seed, omega=None):
    rng = np.random.default_rng(seed)
    z = nlp.initial_guess() + 0.1 * rng.standard_normal(nlp.n)
    z[nlp.lay.n_x:nlp.lay.n_xu] *= 100.0  # forces of realistic size
    if omega is not None:
        xs = z[:nlp.lay.n_x].reshape(nlp.K, -1)
        xs[:, W] = omega * rng.standard_normal((nlp.K, 3))
    return z, rng.standard_normal(nlp.m)


@pytest.mark.parametrize("example", ["jump", "pace", "run", "trot_run", "walk"])
def test_kernels_match_numpy_blocks_on_the_examples(example):
    nlp = QuadrupedNLP(load_scenario(EXAMPLES / f"{example}.json"), SolveOptions())
    z, lam = _point(nlp, 0)
    _assert_same(*_both(nlp, z, lam, 0.7))


@pytest.mark.parametrize("omega", [0.0, 1e-3, 2.0, 60.0])
def test_kernels_match_numpy_blocks_on_both_sides_of_the_series(omega):
    # |½ ω dt| below 0.1 takes the series of sin θ / θ and its derivatives, above it the
    # closed forms; ω = 0 exactly is the series' own point
    scn = make_scenario(goal_euler=(40.0, 10.0, -5.0), dt=0.05)
    nlp = QuadrupedNLP(scn, SolveOptions())
    z, lam = _point(nlp, 1, omega)
    _assert_same(*_both(nlp, z, lam, 1.3))


@pytest.mark.parametrize("options", [SolveOptions(unit_quaternion_constraint=True),
                                     SolveOptions(unit_quaternion_constraint=True, objective="zero")],
                         ids=["unit-quaternion-rows", "unit-quaternion-rows-zero-objective"])
def test_groups_without_kernels_are_added_from_their_blocks(options):
    # unit-norm rows have no kernel: their numpy blocks are summed into the same
    # buffers as the kernels' values (the accurate transcription's: test_kernels_accurate)
    nlp = QuadrupedNLP(make_scenario(goal_euler=(20.0, 0.0, 0.0)), options)
    assert any(not g.has_kernels and not g.constant_jacobian for g in nlp.groups)
    z, lam = _point(nlp, 2, 3.0)
    _assert_same(*_both(nlp, z, lam, 0.4))


@pytest.mark.parametrize("example", ["go2_trot", "go2_payload_jump"])
def test_the_joint_rows_run_as_numpy_blocks_beside_the_kernels(example):
    # solver.joint_limits: the torque rows (and range rows where a solve adds them) have no
    # kernels; their blocks are summed into the kernels' buffers, the same numbers either way
    from quadruped_gui.srbd import N_LEGS
    scn = load_scenario(EXAMPLES / f"{example}.json")
    rows = np.array([[k, i, 2] for k in range(1, 6) for i in range(N_LEGS)])
    nlp = QuadrupedNLP(scn, SolveOptions(joint_limits=True), range_rows=rows)
    plans = {g.name: plan for g, plan in zip(nlp.groups, nlp._jac_plan)}
    assert plans["dynamics"][0] == "kernel"
    assert plans["joint_torque"][0] == "blocks" and plans["joint_range"][0] == "blocks"
    for seed in range(2):
        z, lam = _point(nlp, seed, 2.0)
        _assert_same(*_both(nlp, z, lam, 0.9))


def test_each_kernel_entry_lands_in_its_own_place():
    # the scatter plan covers every Jacobian entry of a kernel group exactly once
    nlp = QuadrupedNLP(load_scenario(EXAMPLES / "trot_run.json"), SolveOptions())
    for g, plan in zip(nlp.groups, nlp._jac_plan):
        if g.has_kernels:
            pos = plan[1]
            assert len(np.unique(pos)) == pos.size
            assert pos.shape == (len(next(iter(g.jac.values())).rows0), sum(len(b.pi) for b in g.jac.values()))


def test_the_kernels_raw_block_values_are_the_references_blocks():
    # a kernel group's values, Jacobian and Hessian block values (for callers that take the
    # blocks, as the finite-difference tests do) are its kernels' numbers in declared order
    from reference_blocks import reference
    nlp = QuadrupedNLP(make_scenario(goal_euler=(20.0, 5.0, 0.0)), SolveOptions())
    z, lam = _point(nlp, 7, 2.0)
    for g, a, off in zip(nlp.groups, nlp._args(z), nlp.offsets):
        if not g.has_kernels:
            continue
        ref = reference(g)
        assert type(ref) is not type(g)
        np.testing.assert_allclose(g.values(*a), ref.values(*a), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(np.concatenate(g.jac_values(*a)), np.concatenate(ref.jac_values(*a)),
                                   rtol=1e-12, atol=1e-12)
        la = lam[off:off + g.n]
        np.testing.assert_allclose(np.concatenate(g.hess_values(*a, la)), np.concatenate(ref.hess_values(*a, la)),
                                   rtol=1e-12, atol=1e-11)


def test_a_plan_of_another_width_is_refused_not_written_past():
    # the kernels do not check indices as they write: a plan that does not match their
    # blocks (declared blocks changed without the kernel) must be an error, not a crash
    nlp = QuadrupedNLP(make_scenario(), SolveOptions())
    dyn = nlp.groups[0]
    xs, us = nlp.lay.split(nlp.initial_guess())
    pos = nlp._jac_plan[0][1]
    with pytest.raises(ValueError, match="declared blocks"):
        dyn.add_jacobian(xs, us, pos[:, :-1].copy(), np.zeros(nlp.jac.nnz))
    with pytest.raises(ValueError, match="declared blocks"):
        dyn.add_jacobian(xs, us, np.concatenate([pos, pos[:, :1]], axis=1), np.zeros(nlp.jac.nnz))
    with pytest.raises(ValueError, match="wrong shape"):
        dyn.add_jacobian(xs, us, pos[:-1].copy(), np.zeros(nlp.jac.nnz))
    with pytest.raises(ValueError, match="wrong shape"):
        dyn.add_jacobian(xs, us, np.zeros((len(pos), kernels.LOC_ENTRIES + 1), np.int64), np.zeros(nlp.jac.nnz))


def test_warm_up_loads_every_kernel():
    # ahead of time: every kernel is the compiled module's
    kernels.warm_up()
    from quadruped_gui.nlp import kernels_aot
    assert kernels.mode() == "aot"
    for name in kernels_aot.SIGNATURES:
        fn = getattr(kernels, name)
        assert type(fn).__name__ == "builtin_function_or_method" and fn.__module__ == kernels_aot.MODULE, name


_WHICH = """
import sys
from quadruped_gui.nlp import kernels
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from quadruped_gui.trajopt import solve
from builders import make_scenario
r = solve(make_scenario(), SolveOptions())
print(kernels.mode(), "numba" in sys.modules, r.status)
"""


@pytest.mark.parametrize("choice, expected", [("", "aot False optimal"), ("jit", "jit True optimal"),
                                              ("python", "python False optimal"),
                                              ("unbuilt", "jit True optimal")])
def test_a_fresh_process_runs_the_kernels_ahead_of_time_without_numba(choice, expected, tmp_path):
    # compiled ahead of time, the kernels load without numba; where that module cannot be
    # built (a note of a failed build: no C compiler), numba compiles them just in time;
    # the variable asks for either, or for the plain functions
    import os
    import subprocess
    import sys
    from builders import ROOT
    from quadruped_gui.nlp import kernels_aot
    assert kernels_aot.build()
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{ROOT / 'tests'}")
    env.pop(kernels.ENV, None)
    if choice == "unbuilt":
        folder = tmp_path / kernels_aot.key()
        (tmp_path / (folder.name + ".failed")).write_text("no C compiler\n")
        env[kernels_aot.CACHE_ENV] = str(tmp_path)
    elif choice:
        env[kernels.ENV] = choice
    out = subprocess.run([sys.executable, "-c", _WHICH], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == expected.split()


def test_a_changed_kernel_source_is_built_anew(tmp_path, monkeypatch):
    # the cache is keyed by the kernels' sources: another key finds nothing built, and a
    # build for it lands in its own folder (here a build that fails leaves its note, and
    # the next process does not try again)
    from quadruped_gui.nlp import kernels_aot
    monkeypatch.setenv(kernels_aot.CACHE_ENV, str(tmp_path))
    kernels_aot.key.cache_clear()
    monkeypatch.setattr(kernels_aot, "key", lambda: "another")
    assert not kernels_aot.built() and kernels_aot.load() is None
    monkeypatch.setattr(kernels_aot.sys, "executable", "/bin/false")
    assert not kernels_aot.build()
    assert kernels_aot.failed() and (tmp_path / "another.failed").is_file()
    assert not kernels_aot.build()  # (no second try)


def test_study_workers_load_the_kernels_before_their_first_candidate():
    # a worker's preload (before it forks a child per candidate) loads them, so that
    # every candidate's small problem uses them without paying their load
    import os
    import subprocess
    import sys
    from builders import ROOT
    code = ("from quadruped_gui.studies import batch; from quadruped_gui.nlp import kernels; "
            "before = kernels.mode(); batch._preload(); print(before, kernels.mode())")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop(kernels.ENV, None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["None", "aot"]


_BROKEN_NUMBA = '''
def njit(**kw):
    def wrap(fn):
        def fail(*a, **k):
            raise RuntimeError("LLVM cannot compile here")
        return fail
    return wrap
'''


@pytest.mark.parametrize("transcription", ["euler", "accurate"])
def test_where_nothing_can_compile_them_the_kernels_run_uncompiled(tmp_path, transcription):
    # a numba that installs but fails to compile (an exotic machine), and no module built
    # ahead of time: the kernels run as plain Python, with a line in the log; the solve
    # converges as before, no traceback
    import os
    import subprocess
    import sys
    from builders import ROOT
    fake = tmp_path / "numba"
    fake.mkdir()
    (fake / "__init__.py").write_text(_BROKEN_NUMBA)
    code = ("import logging; logging.basicConfig(level=logging.WARNING)\n"
            "from quadruped_gui.nlp import kernels\n"
            "from quadruped_gui.trajopt import solve, SolveOptions\n"
            "from builders import make_scenario\n"
            f"r = solve(make_scenario(), SolveOptions(transcription={transcription!r}))\n"
            "print(kernels.mode(), r.status, r.iterations)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT), str(ROOT / "tests")]))
    env["QUADRUPED_GUI_KERNEL_CACHE"] = str(tmp_path / "cache")  # (nothing built: the build fails too)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    mode, status, iterations = out.stdout.split()
    assert (mode, status) == ("python", "optimal")
    assert "the kernels could not be compiled ahead of time" in out.stderr
    assert "the compiled kernels are off: numba could not compile them" in out.stderr
    assert "Traceback" not in out.stderr.split("the compiled kernels are off")[0]


def _terrain_both(make, seed):
    """A terrain problem's (constraints, Jacobian, Hessian) by the kernels, and with the
    terrain's terms, its friction frame and the kernel groups by their numpy reference (two
    problems: the terrain caches are per problem)."""
    fast_nlp = make()
    z, lam = _point(fast_nlp, seed)
    fast = (fast_nlp.constraints(z), fast_nlp.jacobian(z), fast_nlp.hessian(z, lam, 0.9))
    with numpy_terrain():
        slow = numpy_arrays(make(), z, lam, 0.9)
    return fast, slow


@pytest.mark.parametrize("example", ["kerb", "stairs", "ramp", "gap"])
def test_the_terrain_by_the_kernels_matches_its_numpy_on_the_examples(example):
    # the terrain's edge terms and the friction frame (kernels.terms_evaluate, frame_from)
    _assert_same(*_terrain_both(lambda: QuadrupedNLP(load_scenario(EXAMPLES / f"{example}.json"), SolveOptions()), 5))


def test_the_terrain_by_the_kernels_matches_its_numpy_in_the_blends():
    # turned features with wide blends under every foot (the finite-difference problem's)
    from test_trajopt import _group_problem
    _assert_same(*_terrain_both(lambda: _group_problem("terrain"), 6))
