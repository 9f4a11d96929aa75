"""Two source trees' NLP callbacks compared in one process, interleaved.

    python benchmarks/bench_callbacks_ab.py ../base .            # pace, 9 pairs, about 3 minutes
    python benchmarks/bench_callbacks_ab.py ../base . --example jump --pairs 15

Each tree's package is copied under another name (``quadruped_gui_old``,
``quadruped_gui_new``) into a temporary folder, so that both load in one interpreter and
the comparison does not depend on which process ran on a busier moment.  The kernels are
compiled into that folder first (numba's cache), so the first run takes a minute or two.
For each transcription it times, on the example's initial guess and random multipliers,
each kernel group (dynamics, foot boxes: values, Jacobian, Hessian) and all the callbacks
together (the numpy blocks, the tests' reference now, are not timed here).  Printed per line: the
median µs of each tree (best of 3 per pair) and the median of the pairs' new/old ratios.
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import statistics
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np


def _load(folder: Path, tag: str, tree: Path):
    shutil.copytree(tree / "quadruped_gui", folder / f"quadruped_gui_{tag}",
                    ignore=shutil.ignore_patterns("*.nbi", "*.nbc", "*.pyc"))
    pkg = f"quadruped_gui_{tag}"
    importlib.import_module(pkg + ".nlp.kernels").activate()
    return importlib.import_module(pkg + ".nlp.problem"), importlib.import_module(pkg + ".files.scenario")


def _callbacks(problem, scenario_mod, path: Path, transcription: str) -> dict:
    nlp = problem.QuadrupedNLP(scenario_mod.load_scenario(path), problem.SolveOptions(transcription=transcription))
    nlp.kernels = True
    nlp._plan_kernels()
    z = nlp.initial_guess()
    args = nlp._args(z)
    lam = np.random.default_rng(0).normal(size=nlp.m)
    fs = {}
    for gi, g in enumerate(nlp.groups):
        if not g.has_kernels:
            continue
        a = args[gi]
        lg = np.ascontiguousarray(lam[nlp.offsets[gi]:nlp.offsets[gi] + g.n])
        vb, jb, hb = np.empty(g.n), np.zeros(nlp.jac.nnz), np.zeros(nlp.hess.nnz)
        jp, hp = nlp._jac_plan[gi][1], nlp._hess_plan[gi][1]
        fs[f"{g.name} values"] = lambda g=g, a=a, vb=vb: g.fill_values(*a, vb)
        fs[f"{g.name} Jacobian"] = lambda g=g, a=a, jb=jb, jp=jp: g.add_jacobian(*a, jp, jb)
        fs[f"{g.name} Hessian"] = lambda g=g, a=a, lg=lg, hb=hb, hp=hp: g.add_hessian(*a, lg, hp, hb)

    def every():
        nlp.constraints(z)
        nlp.jacobian(z)
        nlp.hessian(z, lam, 1.0)

    fs["constraints, kernels"] = lambda: nlp.constraints(z)
    fs["Jacobian, kernels"] = lambda: nlp.jacobian(z)
    fs["Hessian, kernels"] = lambda: nlp.hessian(z, lam, 1.0)
    fs["all callbacks, kernels"] = every
    return fs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--example", default="pace")
    ap.add_argument("--pairs", type=int, default=9)
    args = ap.parse_args(argv)
    scenario = (args.new / "examples" / f"{args.example}.json").resolve()
    with tempfile.TemporaryDirectory() as tmp:
        sys.path.insert(0, tmp)
        mods = {tag: _load(Path(tmp), tag, tree.resolve()) for tag, tree in (("old", args.old), ("new", args.new))}
        for tr in ("euler", "accurate"):
            fs = {tag: _callbacks(*mods[tag], scenario, tr) for tag in mods}
            for name in fs["old"]:
                number = 20 if "numpy" in name else 200
                times = {"old": [], "new": []}
                for rep in range(args.pairs):
                    for tag in (("old", "new") if rep % 2 == 0 else ("new", "old")):
                        times[tag].append(min(timeit.repeat(fs[tag][name], number=number, repeat=3)) / number * 1e6)
                ratio = statistics.median(b / a for a, b in zip(times["old"], times["new"]))
                print(f"{args.example} {tr:9s} {name:24s} old {statistics.median(times['old']):8.1f} µs  "
                      f"new {statistics.median(times['new']):8.1f} µs  new/old {ratio:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
