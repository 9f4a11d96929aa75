"""Joint-limits benchmark: each robot example solved with and without ``solver.joint_limits``.

    python benchmarks/bench_joint_limits.py                  # the five examples, median of 3
    python benchmarks/bench_joint_limits.py --repeats 1 --only go2_trot

Each example (a file with ``"solver": {"joint_limits": true}``) is solved without joint
limits and with them, interleaved (off, on, off, on, …) in one process: the dynamics and the
boxes by their compiled kernels, the joint groups as numpy blocks beside them, as every
solve runs (the command line's and the window's alike).  The table gives the
iterations, the median wall time and the median CPU time of the process (the machine may be
shared: the CPU time is the steadier figure) of each, and the ratios of the medians (on /
off).  The issue's target is a ratio ≤ 1.5.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.files.scenario import scenario_from_dict  # noqa: E402
from quadruped_gui.nlp import kernels  # noqa: E402
from quadruped_gui.trajopt import solve, solve_options  # noqa: E402

EXAMPLES = ("go2_trot", "anymal_c_trot", "spot_trot", "b2_trot", "go2_payload_jump")


def timed(scn, settings):
    w0, c0 = time.perf_counter(), time.process_time()
    r = solve(scn, solve_options(settings))
    return time.perf_counter() - w0, time.process_time() - c0, r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", choices=EXAMPLES, action="append")
    args = ap.parse_args(argv)
    kernels.warm_up()
    print(f"median of {args.repeats} interleaved runs\n")
    print("| example | knots | off iterations | off s | off CPU s | on iterations | on s | on CPU s "
          "| ratio | CPU ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    worst = worst_cpu = 0.0
    for name in args.only or EXAMPLES:
        d = json.loads((ROOT / "examples" / f"{name}.json").read_text())
        scn = scenario_from_dict(copy.deepcopy(d))
        base = dict(d.get("solver", {}))
        runs = {"off": dict(base, joint_limits=False), "on": dict(base, joint_limits=True)}
        wall = {k: [] for k in runs}
        cpu = {k: [] for k in runs}
        its = {}
        for _ in range(args.repeats):
            for kind, settings in runs.items():
                w, c, r = timed(scn, settings)
                if r.status != "optimal":
                    print(f"{name} ({kind}): {r.status}: {r.message}", file=sys.stderr)
                wall[kind].append(w)
                cpu[kind].append(c)
                its[kind] = r.iterations
        wo, wn = statistics.median(wall["off"]), statistics.median(wall["on"])
        co, cn = statistics.median(cpu["off"]), statistics.median(cpu["on"])
        worst, worst_cpu = max(worst, wn / wo), max(worst_cpu, cn / co)
        print(f"| {name} | {scn.timing.n_knots} | {its['off']} | {wo:.2f} | {co:.2f} | {its['on']} | {wn:.2f} "
              f"| {cn:.2f} | {wn / wo:.2f} | {cn / co:.2f} |")
    print(f"\nlargest ratio {worst:.2f}, CPU {worst_cpu:.2f} (target ≤ 1.5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
