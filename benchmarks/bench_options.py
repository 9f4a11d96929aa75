"""IPOPT options judged on iteration counts that rounding cannot flip.

    python benchmarks/bench_options.py                  # every set below, about 15 minutes
    python benchmarks/bench_options.py --only "sigma_max 10" --starts 6
    python benchmarks/bench_options.py --wide "sigma_max 10"   # the defaults against one set on 43 other rows
    python benchmarks/bench_options.py --wide "min_refinement_steps 1" --min-knots 101 --transcription euler --starts 6
    python benchmarks/bench_options.py --wide "nlp_scaling_method gradient-based"   # forces in newtons
    python benchmarks/bench_options.py --timed "min_refinement_steps 1" --pairs 9    # seconds, A/B in turn

A single solve's iteration count on pace or run moves by ±10 % when the start changes
by 1e-12 (bench_rounding.py), so each example is solved from its initial guess and from
``--starts − 1`` copies perturbed by 1e-12, and the median count is printed per example
(1000 for a solve that did not converge), with the total seconds of the set's solves.
``--wide SET`` compares the defaults with one set on bench_solver's other scenarios and
long horizons and bench_fidelity's more scenarios (Euler), and on the examples and
those (accurate transcription): the median count of 3 starts and how many converged.
Solves use the compiled kernels, as the window's do.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.nlp import kernels  # noqa: E402
from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve  # noqa: E402

kernels.warm_up()

EXAMPLES = ["jump", "pace", "run", "trot_run", "walk"]
SETS = {
    "(the defaults)": {},
    "corrector_type affine": {"corrector_type": "affine"},
    "alpha_for_y min-dual-infeas": {"alpha_for_y": "min-dual-infeas"},
    "alpha_for_y safer-min-dual-infeas": {"alpha_for_y": "safer-min-dual-infeas"},
    "alpha_for_y full": {"alpha_for_y": "full"},
    "alpha_for_y bound-mult": {"alpha_for_y": "bound-mult"},
    "recalc_y yes": {"recalc_y": "yes"},
    "nlp_scaling_method none": {"nlp_scaling_method": "none"},
    "bound_push, bound_frac 1e-4": {"bound_push": 1e-4, "bound_frac": 1e-4},
    "bound_push, bound_frac 0.1": {"bound_push": 0.1, "bound_frac": 0.1},
    "adaptive_mu_globalization kkt-error": {"adaptive_mu_globalization": "kkt-error"},
    "adaptive_mu_globalization never-monotone-mode": {"adaptive_mu_globalization": "never-monotone-mode"},
    "max_soc 0": {"max_soc": 0},
    "watchdog_shortened_iter_trigger 0": {"watchdog_shortened_iter_trigger": 0},
    "bound_mult_init_method mu-based": {"bound_mult_init_method": "mu-based"},
    "constr_mult_init_max 0": {"constr_mult_init_max": 0.0},
    "tau_min 0.95": {"tau_min": 0.95},
    "mu_oracle probing": {"mu_oracle": "probing"},
    **{f"sigma_max {v:g}": {"sigma_max": v} for v in (1.0, 3.0, 5.0, 10.0, 20.0, 40.0)},
    # the Hessian's perturbation for inertia (fewer factorisations per iteration?)
    **{f"perturb_dec_fact {v:g}": {"perturb_dec_fact": v} for v in (0.6, 0.9)},
    **{f"perturb_inc_fact {v:g}": {"perturb_inc_fact": v} for v in (2.0, 3.0, 4.0, 5.0)},
    "perturb_inc_fact_first 10": {"perturb_inc_fact_first": 10.0},
    **{f"first_hessian_perturbation {v:g}": {"first_hessian_perturbation": v} for v in (1e-3, 1e-2, 1e-1)},
    "perturb_inc_fact 4, first_hessian_perturbation 1e-2": {"perturb_inc_fact": 4.0, "first_hessian_perturbation": 1e-2},
    # IPOPT's inertia-free curvature test (the accurate transcription's default) on Euler
    **{f"neg_curv_test_tol {v:g}": {"neg_curv_test_tol": v} for v in (1e-12, 1e-10, 1e-8)},
    "neg_curv_test_tol 1e-12, neg_curv_test_reg no": {"neg_curv_test_tol": 1e-12, "neg_curv_test_reg": "no"},
    # no iterative refinement step unless the residual asks for one (IPOPT's default: at least one)
    "min_refinement_steps 0": {"min_refinement_steps": 0},
    # IPOPT's default, which solve() replaces on Euler horizons above 100 knots
    "min_refinement_steps 1": {"min_refinement_steps": 1},
    # IPOPT's own scaling instead of the forces in units of their bound (QuadrupedNLP.scaling)
    "nlp_scaling_method gradient-based": {"nlp_scaling_method": "gradient-based"},
}


def _perturbed(nlp, n: int):
    z0 = nlp.initial_guess()
    return [z0] + [np.clip(z0 * (1 + 1e-12 * np.random.default_rng(s).standard_normal(nlp.n)), nlp.lb, nlp.ub)
                   for s in range(n - 1)]


def wide(name: str, n_starts: int = 3, min_knots: int = 0, transcription: str | None = None) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_fidelity
    import bench_solver
    others = [make() for make in bench_solver.VARIETY + bench_solver.LONG[:-1] + bench_fidelity.MORE]
    fewer = [make() for make in bench_solver.VARIETY + bench_fidelity.MORE]
    cases = [(sc, "euler") for sc in others] + [(sc, "accurate") for sc in bench_solver.examples() + fewer]
    cases = [(sc, tr) for sc, tr in cases
             if sc.timing.n_knots >= min_knots and transcription in (None, tr)]
    print(f"| scenario | transcription | K | defaults: median iterations, converged | `{name}` |")
    print("|---|---|---|---|---|")
    for sc, tr in cases:
        nlp = QuadrupedNLP(sc, SolveOptions(transcription=tr))
        cells = []
        for extra in ({}, SETS[name]):
            its, ok = [], 0
            for z in _perturbed(nlp, n_starts):
                r = solve(sc, SolveOptions(transcription=tr, extra_ipopt=dict(extra)), x0=z)
                its.append(r.iterations)
                ok += r.status == "optimal"
            cells.append(f"{statistics.median(its):g}, {ok}/{n_starts}")
        print(f"| {sc.name} | {tr} | {sc.timing.n_knots} | {cells[0]} | {cells[1]} |", flush=True)


def timed(name: str, pairs: int = 9, transcription: str = "euler") -> None:
    """The five examples solved with the defaults and with one set in turn, ``pairs``
    times each: iterations, median seconds, and the median of the pairwise time ratios."""
    print(f"| example | iterations: defaults / `{name}` | median s: defaults / `{name}` | pairwise ratio, median |")
    print("|---|---|---|---|")
    base, other = SolveOptions(transcription=transcription), SolveOptions(transcription=transcription,
                                                                          extra_ipopt=dict(SETS[name]))
    everything = []
    for ex in EXAMPLES:
        sc = load_scenario(ROOT / "examples" / f"{ex}.json")
        solve(sc, base), solve(sc, other)  # not counted: the first call of each
        ta, tb = [], []
        for _ in range(pairs):
            a, b = solve(sc, base), solve(sc, other)
            ta.append(a.solve_seconds)
            tb.append(b.solve_seconds)
        ratios = [y / x for x, y in zip(ta, tb)]
        everything += ratios
        print(f"| {ex} | {a.iterations} / {b.iterations} | {statistics.median(ta):.3f} / {statistics.median(tb):.3f} "
              f"| {statistics.median(ratios):.3f} |", flush=True)
    print(f"\nall {len(everything)} pairs: median ratio {statistics.median(everything):.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--starts", type=int, help="solves per example (the first unperturbed; default 4, 3 with --wide)")
    ap.add_argument("--only", action="append", choices=list(SETS))
    ap.add_argument("--wide", choices=list(SETS), metavar="SET")
    ap.add_argument("--min-knots", type=int, default=0, help="--wide: only the rows of at least this many knots")
    ap.add_argument("--transcription", choices=["euler", "accurate"],
                    help="--wide: only the rows of this one; --timed: solve with it (default euler)")
    ap.add_argument("--timed", choices=list(SETS), metavar="SET",
                    help="time the examples with the defaults and with SET in turn (--pairs times)")
    ap.add_argument("--pairs", type=int, default=9, help="--timed: solves of each side per example")
    a = ap.parse_args()
    if a.timed:
        timed(a.timed, a.pairs, a.transcription or "euler")
        return
    if a.wide:
        wide(a.wide, a.starts or 3, a.min_knots, a.transcription)
        return
    scenarios = {ex: load_scenario(ROOT / "examples" / f"{ex}.json") for ex in EXAMPLES}
    starts = {ex: _perturbed(QuadrupedNLP(sc, SolveOptions()), a.starts or 4) for ex, sc in scenarios.items()}
    print("| IPOPT option | " + " | ".join(EXAMPLES) + " | sum | seconds |")
    print("|---" * (len(EXAMPLES) + 3) + "|")
    for name, extra in SETS.items():
        if a.only and name not in a.only:
            continue
        medians, seconds = [], 0.0
        for ex in EXAMPLES:
            its = []
            for z in starts[ex]:
                t = time.perf_counter()
                r = solve(scenarios[ex], SolveOptions(extra_ipopt=dict(extra)), x0=z)
                seconds += time.perf_counter() - t
                its.append(r.iterations if r.status == "optimal" else 1000)
            medians.append(statistics.median(its))
        print(f"| `{name}` | " + " | ".join(f"{m:g}" for m in medians) + f" | {sum(medians):g} | {seconds:.1f} |",
              flush=True)


if __name__ == "__main__":
    main()
