"""How much of a solve's iteration count and status is rounding: each case solved from
its initial guess and from copies of it perturbed by 1e-12 (relative, one random draw per
seed), by the numpy blocks and by the compiled kernels (which differ from the blocks in
the last bits: they sum in another order).

    python benchmarks/bench_rounding.py                # about 5 minutes
    python benchmarks/bench_rounding.py --seeds 3 --only pace-lm

Prints, per case and path, the iterations (and status when not optimal) of the
unperturbed solve and of each perturbed one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # (the numpy reference of the kernels)

import reference_blocks  # noqa: E402
from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve  # noqa: E402

CASES = {
    "pace": ("pace", SolveOptions()),
    "run": ("run", SolveOptions()),
    "jump": ("jump", SolveOptions()),
    "pace-lm": ("pace", SolveOptions(hessian="limited-memory")),
    "pace-unit-q": ("pace", SolveOptions(unit_quaternion_constraint=True)),
    "run-unit-q": ("run", SolveOptions(unit_quaternion_constraint=True)),
}


def _outcome(r) -> str:
    return str(r.iterations) if r.status == "optimal" else f"{r.iterations} {r.status}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--only", choices=list(CASES))
    a = ap.parse_args()
    print("| case | path | unperturbed | perturbed by 1e-12 (one solve per seed) |")
    print("|---|---|---|---|")
    for name, (example, options) in CASES.items():
        if a.only and name != a.only:
            continue
        sc = load_scenario(ROOT / "examples" / f"{example}.json")
        for path in ("numpy", "kernels"):
            with reference_blocks.path(path):
                nlp = QuadrupedNLP(sc, options)
                z0 = nlp.initial_guess()
                outs = [_outcome(solve(sc, options, x0=z0))]
                for seed in range(a.seeds):
                    noise = np.random.default_rng(seed).standard_normal(nlp.n)
                    z = np.clip(z0 * (1.0 + 1e-12 * noise), nlp.lb, nlp.ub)
                    outs.append(_outcome(solve(sc, options, x0=z)))
            print(f"| {name} | {path} | {outs[0]} | {', '.join(outs[1:])} |", flush=True)


if __name__ == "__main__":
    main()
