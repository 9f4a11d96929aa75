"""Two source trees compared as the window's solver process solves: kernels loaded ahead.

    python benchmarks/bench_window_ab.py OLD .              # 3 pairs per row, about 4 minutes
    python benchmarks/bench_window_ab.py OLD . --pairs 5 --only pace

For each example and transcription, one fresh process per tree loads the kernels
(``kernels.warm_up()``, as the solver process does at its start), solves once, then times
three more solves (CPU seconds of the process, median).  The two trees run in turn, the
order alternating per pair.  Printed per row: status and iterations of each tree, the
medians of the trees' times and the median of the pairs' new/old ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

EXAMPLES = ("jump", "pace", "run", "trot_run", "walk")

_ONE = """
import statistics, sys, time
from quadruped_gui.nlp import kernels
kernels.warm_up()
from quadruped_gui.files.scenario import load_scenario
from quadruped_gui.trajopt import solve, SolveOptions
sc = load_scenario(sys.argv[1])
o = SolveOptions(transcription=sys.argv[2])
r = solve(sc, o)
ts = []
for _ in range(3):
    c = time.process_time()
    r = solve(sc, o)
    ts.append(time.process_time() - c)
print(statistics.median(ts), r.status, r.iterations)
"""


def one(tree: Path, example: str, transcription: str) -> tuple[float, str, int]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.pop("QUADRUPED_GUI_KERNELS", None)
    out = subprocess.run([sys.executable, "-c", _ONE, str(tree / "examples" / f"{example}.json"), transcription],
                         env=env, cwd=tree, capture_output=True, text=True, check=True)
    t, status, iterations = out.stdout.split()[-3:]
    return float(t), status, int(iterations)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--only", choices=EXAMPLES, action="append")
    args = ap.parse_args(argv)
    old, new = args.old.resolve(), args.new.resolve()
    print("| example | transcription | status, iterations old / new | CPU s old / new | new / old (median of the pairs) |")
    print("|---|---|---|---|---|")
    for transcription in ("euler", "accurate"):
        for ex in args.only or EXAMPLES:
            o, n = [], []
            for pair in range(args.pairs):
                first, second = ((old, o), (new, n)) if pair % 2 == 0 else ((new, n), (old, o))
                for tree, runs in (first, second):
                    runs.append(one(tree, ex, transcription))
            ratio = statistics.median(b[0] / a[0] for a, b in zip(o, n))
            print(f"| {ex} | {transcription} | {o[-1][1]} {o[-1][2]} / {n[-1][1]} {n[-1][2]} "
                  f"| {statistics.median(a[0] for a in o):.3f} / {statistics.median(b[0] for b in n):.3f} "
                  f"| {ratio:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
