"""Compiled kernels (nlp/kernels.py) against their numpy reference (tests/reference_blocks.py), in one run.

    python benchmarks/bench_kernels.py                 # all tables, about 3 minutes
    python benchmarks/bench_kernels.py --only solves --repeats 5
    python benchmarks/bench_kernels.py --transcription accurate --only evals   # the accurate problems

Tables:

* ``startup``: what a process pays once: compiling the kernels ahead of time into an
  empty cache, loading the compiled module in a fresh process, and importing the solver;
* ``evals``: one evaluation of the constraints, the Jacobian and the Hessian by each path
  (median of 50, at a perturbed initial guess), on the examples and on trots of K = 101 …
  2001 knots (cost per knot: linear in K?), then the objective and its gradient (numpy
  on both paths) and the problem's set-up (``QuadrupedNLP``, median of 20);
* ``solves``: each example solved by each path in turn (median of ``--repeats``): status,
  iterations, wall seconds, callbacks per iteration.

``--transcription accurate`` builds the accurate problems (exact translation,
Hermite–Simpson rotation) for ``evals`` and ``solves`` instead of the Euler ones.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # (the numpy reference of the kernels)

import reference_blocks  # noqa: E402
from quadruped_gui.nlp import kernels  # noqa: E402
from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions  # noqa: E402
from quadruped_gui.files.scenario import load_scenario, scenario_from_dict  # noqa: E402
from quadruped_gui.trajopt import solve  # noqa: E402

EXAMPLES = ["jump", "pace", "run", "trot_run", "walk"]


def _trot(total, dt):
    return scenario_from_dict({
        "format": "quadruped-gui/scenario@1", "name": f"trot_{total:g}s_dt{dt:g}",
        "timing": {"total_time": total, "cycle_period": 1.0, "gait_period": 0.5, "dt": dt},
        "initial": {"position": [1, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
        "final": {"position": [1 + 0.1 * total, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
        "presets": ["trot"] * round(total)})


def _python(code: str, env: dict) -> float:
    """Seconds of one fresh ``python -c code`` (it prints its own figure)."""
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def startup() -> None:
    load = ("import time; t = time.perf_counter(); from quadruped_gui.nlp import kernels; kernels.warm_up(); "
            "print(time.perf_counter() - t)")
    imp = "import time; t = time.perf_counter(); import quadruped_gui.trajopt; print(time.perf_counter() - t)"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with tempfile.TemporaryDirectory() as cache:
        cold = dict(env, QUADRUPED_GUI_KERNEL_CACHE=cache)
        compile_s = _python(load, cold)
        loads = [_python(load, cold) for _ in range(3)]
    imports = [_python(imp, env) for _ in range(3)]
    print("| once per process | seconds |")
    print("|---|---|")
    print(f"| compile every kernel ahead of time into an empty cache (the first solve after install) | {compile_s:.2f} |")
    print(f"| load the compiled module from the cache (median of 3) | {statistics.median(loads):.3f} |")
    print(f"| import the solver (`quadruped_gui.trajopt`; median of 3) | {statistics.median(imports):.2f} |")
    print()


def _median_us(fn, n=50) -> float:
    fn()
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e6


def evals(transcription: str) -> None:
    cases = [(ex, load_scenario(ROOT / "examples" / f"{ex}.json")) for ex in EXAMPLES]
    cases += [(f"trot K={round(t / 0.01) + 1}", _trot(t, 0.01)) for t in (1.0, 5.0, 20.0)]
    print("| problem | K | constraints µs numpy / kernels | Jacobian µs numpy / kernels | Hessian µs numpy / kernels "
          "| kernels: Jacobian + Hessian µs per knot | largest difference | objective + gradient µs | set-up ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, sc in cases:
        options = SolveOptions(transcription=transcription)
        setup_ms = _median_us(lambda: QuadrupedNLP(sc, options), n=20) / 1e3  # (kernel plans included)
        nlp = QuadrupedNLP(sc, options)
        with reference_blocks.numpy_groups():
            ref_nlp = QuadrupedNLP(sc, options)
        rng = np.random.default_rng(0)
        z = nlp.initial_guess() + 1e-2 * rng.standard_normal(nlp.n)
        lam = rng.standard_normal(nlp.m)
        row, diff = [], 0.0
        for name_ in ("constraints", "jacobian", "hessian"):
            def call(p, name_=name_):
                return getattr(p, name_)(z, lam, 0.5) if name_ == "hessian" else getattr(p, name_)(z)
            with reference_blocks.numpy_groups():
                slow, ref = _median_us(lambda: call(ref_nlp)), call(ref_nlp)
            fast, val = _median_us(lambda: call(nlp)), call(nlp)
            diff = max(diff, float(np.abs(val - ref).max() / max(1.0, np.abs(ref).max())))
            row.append((slow, fast))
        per_knot = (row[1][1] + row[2][1]) / nlp.K
        objective_us = _median_us(lambda: nlp.objective(z)) + _median_us(lambda: nlp.gradient(z))  # (numpy on both paths)
        print(f"| {name} | {nlp.K} | " + " | ".join(f"{s:.0f} / {f:.0f}" for s, f in row)
              + f" | {per_knot:.2f} | {diff:.1e} | {objective_us:.0f} | {setup_ms:.1f} |")
    print()


def solves(repeats: int, transcription: str) -> None:
    print("| example | numpy: status, iterations, median s | kernels: status, iterations, median s | kernels / numpy time "
          "| callbacks ms per iteration numpy / kernels |")
    print("|---|---|---|---|---|")
    ratios = []
    for ex in EXAMPLES:
        sc = load_scenario(ROOT / "examples" / f"{ex}.json")
        out = {}
        for path in ("numpy", "kernels"):
            out[path] = {"t": [], "cb": []}
        for _ in range(repeats):  # the two paths in turn, so that both see the same minute
            for path in ("numpy", "kernels"):
                with reference_blocks.path(path):
                    t = time.perf_counter()
                    r = solve(sc, SolveOptions(transcription=transcription,
                                               extra_ipopt={"print_timing_statistics": "yes"}))
                    out[path]["t"].append(time.perf_counter() - t)
                out[path]["r"] = r
        cells = []
        for path in ("numpy", "kernels"):
            r = out[path]["r"]
            cells.append(f"{r.status}, {r.iterations}, {statistics.median(out[path]['t']):.3f}")
        ratio = statistics.median(out["kernels"]["t"]) / statistics.median(out["numpy"]["t"])
        ratios.append(ratio)
        cb = [_callbacks_per_iteration(sc, path, transcription) for path in ("numpy", "kernels")]
        print(f"| {ex} | {cells[0]} | {cells[1]} | {ratio:.2f} | {cb[0]:.2f} / {cb[1]:.2f} |")
    print(f"\nkernels / numpy: median {statistics.median(ratios):.2f}, largest {max(ratios):.2f}\n")


def _callbacks_per_iteration(sc, path: str, transcription: str) -> float:
    """Milliseconds per iteration spent in the five callbacks (timed around them)."""
    spent = [0.0]
    names = ("objective", "gradient", "constraints", "jacobian", "hessian")
    saved = {n: getattr(QuadrupedNLP, n) for n in names}

    def timed(fn):
        def run(self, *a):
            t = time.perf_counter()
            try:
                return fn(self, *a)
            finally:
                spent[0] += time.perf_counter() - t
        return run
    try:
        for n in names:
            setattr(QuadrupedNLP, n, timed(saved[n]))
        with reference_blocks.path(path):
            r = solve(sc, SolveOptions(transcription=transcription))
    finally:
        for n in names:
            setattr(QuadrupedNLP, n, saved[n])
    return spent[0] / max(r.iterations, 1) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", choices=["startup", "evals", "solves"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--transcription", choices=["euler", "accurate"], default="euler",
                    help="the problems of evals and solves (default: euler)")
    a = ap.parse_args()
    kernels.warm_up()
    if a.only in (None, "startup"):
        startup()
    if a.only in (None, "evals"):
        evals(a.transcription)
    if a.only in (None, "solves"):
        solves(a.repeats, a.transcription)


if __name__ == "__main__":
    main()
