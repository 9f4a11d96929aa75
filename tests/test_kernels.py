"""The compiled kernels (nlp/kernels.py) give the numpy blocks' numbers.

The numpy blocks are checked against finite differences in test_trajopt; here every
value the kernels add to IPOPT's buffers is compared with the numpy path's, on the
examples and on points that reach both branches of the exponential step's series
(the accurate transcription's kernel: test_kernels_accurate).
"""
import numpy as np
import pytest

from quadruped_gui.nlp import kernels
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.srbd import W

from builders import EXAMPLES, make_scenario

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="numba is not installed (a dependency)")


def _both(nlp, z, lam, sigma):
    """(constraints, Jacobian values, Hessian values) by the kernels and by the numpy blocks."""
    assert nlp.kernels
    fast = (nlp.constraints(z), nlp.jacobian(z), nlp.hessian(z, lam, sigma))
    nlp.kernels = False
    try:
        slow = (nlp.constraints(z), nlp.jacobian(z), nlp.hessian(z, lam, sigma))
    finally:
        nlp.kernels = True
    return fast, slow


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
    assert nlp.kernels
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


def test_the_variable_switches_the_kernels_off(monkeypatch):
    monkeypatch.setenv(kernels.ENV, "numpy")
    assert not kernels.enabled()
    nlp = QuadrupedNLP(make_scenario(), SolveOptions())
    assert not nlp.kernels
    monkeypatch.delenv(kernels.ENV)
    assert kernels.enabled()
    assert QuadrupedNLP(make_scenario(), SolveOptions()).kernels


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
    # ahead of time: every kernel is the compiled module's; just in time: compiled by numba
    kernels.warm_up()
    from quadruped_gui.nlp import kernels_aot
    for name in kernels_aot.SIGNATURES:
        fn = getattr(kernels, name)
        if kernels._aot:
            assert type(fn).__name__ == "builtin_function_or_method" and fn.__module__ == kernels_aot.MODULE, name
        elif name not in ("terms_evaluate", "frame_from"):  # (compiled by the first terrain problem)
            assert fn.signatures, name


_WHICH = """
import sys
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from builders import make_scenario
small = QuadrupedNLP(make_scenario(), SolveOptions()).kernels
numba_loaded = "numba" in sys.modules
big = QuadrupedNLP(make_scenario(total_time=20.0, cycle_period=1.0, gait_period=0.5, dt=0.01), SolveOptions())
print(small, numba_loaded, big.K, big.kernels)
"""


@pytest.mark.parametrize("choice, expected", [("", "True False 2001 True"), ("numba", "True False 2001 True"),
                                              ("jit", "True True 2001 True"), ("numpy", "False False 2001 False"),
                                              ("unbuilt", "False False 2001 True")])
def test_a_fresh_process_uses_the_kernels_everywhere_ahead_of_time(choice, expected, tmp_path):
    # with the kernels compiled ahead of time, every problem uses them and numba is not
    # imported; compiled just in time (where that module cannot be built, or asked for),
    # a single small solve (the command line's) does not pay numba's start-up, a long
    # horizon does
    import os
    import subprocess
    import sys
    from builders import ROOT
    from quadruped_gui.nlp import kernels_aot
    kernels_aot.build()
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{ROOT / 'tests'}")
    env.pop(kernels.ENV, None)
    if choice == "unbuilt":  # an empty cache where building failed before
        folder = tmp_path / kernels_aot.key()
        (tmp_path / (folder.name + ".failed")).write_text("no C compiler\n")
        env[kernels_aot.CACHE_ENV] = str(tmp_path)
    elif choice:
        env[kernels.ENV] = choice
    out = subprocess.run([sys.executable, "-c", _WHICH], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == expected.split()


def test_study_workers_load_the_kernels_before_their_first_candidate():
    # a worker's preload (before it forks a child per candidate) loads them, so that
    # every candidate's small problem uses them without paying their load
    import os
    import subprocess
    import sys
    from builders import ROOT
    code = ("from quadruped_gui.studies import batch; from quadruped_gui.nlp import kernels; "
            "before = kernels._active; batch._preload(); print(before, kernels._active)")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop(kernels.ENV, None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]


_BROKEN_NUMBA = '''
def njit(**kw):
    def wrap(fn):
        def fail(*a, **k):
            raise RuntimeError("LLVM cannot compile here")
        return fail
    return wrap
'''


@pytest.mark.parametrize("transcription", ["euler", "accurate"])
def test_where_numba_cannot_compile_the_numpy_blocks_solve(tmp_path, transcription):
    # a numba that installs but fails to compile (an exotic machine) turns the kernels
    # off with a line in the log; the solve runs on the numpy blocks, no traceback
    import os
    import subprocess
    import sys
    from builders import ROOT
    fake = tmp_path / "numba"
    fake.mkdir()
    (fake / "__init__.py").write_text(_BROKEN_NUMBA)
    code = ("import logging; logging.basicConfig(level=logging.WARNING)\n"
            "from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions\n"
            "from quadruped_gui.trajopt import solve\n"
            "from builders import make_scenario\n"
            "sc = make_scenario()\n"
            f"o = SolveOptions(transcription={transcription!r})\n"
            "print(QuadrupedNLP(sc, o).kernels, solve(sc, o).status)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT), str(ROOT / "tests")]))
    env[kernels.ENV] = "numba"
    env["QUADRUPED_GUI_KERNEL_CACHE"] = str(tmp_path / "cache")  # (nothing built: the build fails too)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "optimal"]
    assert "the kernels could not be compiled ahead of time" in out.stderr
    assert "the compiled kernels are off: numba could not compile them" in out.stderr


def _terrain_both(make, seed):
    """A terrain problem's (constraints, Jacobian, Hessian) with the terrain evaluated by the
    kernels and by numpy (two problems: the terrain caches are per problem)."""
    from quadruped_gui.nlp.terrain_groups import use_kernels
    fast_nlp, slow_nlp = make(), make()
    assert fast_nlp.kernels
    slow_nlp.kernels = False
    use_kernels(slow_nlp.groups, False)
    z, lam = _point(fast_nlp, seed)
    out = []
    for nlp in (fast_nlp, slow_nlp):
        out.append((nlp.constraints(z), nlp.jacobian(z), nlp.hessian(z, lam, 0.9)))
    return out


@pytest.mark.parametrize("example", ["kerb", "stairs", "ramp", "gap"])
def test_the_terrain_by_the_kernels_matches_its_numpy_on_the_examples(example):
    # the terrain's edge terms and the friction frame (kernels.terms_evaluate, frame_from)
    _assert_same(*_terrain_both(lambda: QuadrupedNLP(load_scenario(EXAMPLES / f"{example}.json"), SolveOptions()), 5))


def test_the_terrain_by_the_kernels_matches_its_numpy_in_the_blends():
    # turned features with wide blends under every foot (the finite-difference problem's)
    from test_trajopt import _group_problem
    _assert_same(*_terrain_both(lambda: _group_problem("terrain"), 6))
