"""Terrain benchmark: each terrain example against the same gait on flat ground.

    python benchmarks/bench_terrain.py                 # the four terrain examples, median of 3
    python benchmarks/bench_terrain.py --repeats 1 --only kerb
    python benchmarks/bench_terrain.py --shifts=-0.06,-0.03,0,0.03,0.06   # iterations only

The flat twin of an example is the same file without its ``terrain`` key and with its goal
z lowered by the terrain height under the goal (so the body stands as high above the
ground as it does on the terrain). The two are solved interleaved (flat, terrain, flat,
terrain, …) in one process with the compiled kernels, as the window's solver process does;
the table gives the iterations and the median wall time of each, the ratio of the
medians (terrain / flat), and the ratio of the median CPU times of the process (steadier
than wall time when other work shares the machine). The issue's target is a ratio ≤ 2.

IPOPT's iteration counts on terrain jump by tens for a centimetre moved: ``--shifts``
solves each terrain example with its goal moved along x by each shift (m) and prints the
iterations of each and their median (the measure of docs/decisions/terrain-iterations.md).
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
from quadruped_gui.terrain import terrain_from_dict  # noqa: E402
from quadruped_gui.trajopt import solve  # noqa: E402

TERRAIN_EXAMPLES = ("kerb", "stairs", "ramp", "gap")


def flat_twin(d: dict) -> dict:
    """The example without its terrain, its goal z lowered by the terrain height under it."""
    flat = copy.deepcopy(d)
    terrain = terrain_from_dict(flat.pop("terrain"))
    x, y, z = flat["final"]["position"]
    h = float(terrain.evaluate(x, y, order=0)[0])
    flat["final"]["position"] = [x, y, z - h]
    flat["name"] = d["name"] + " (flat)"
    return flat


def timed(scn):
    """(wall s, CPU s of this process, result): the CPU time is steadier on a shared machine."""
    t0, c0 = time.perf_counter(), time.process_time()
    r = solve(scn)
    return time.perf_counter() - t0, time.process_time() - c0, r


def iterations_over_shifts(names, shifts) -> int:
    print("| example | " + " | ".join(f"goal x {v:+.2f}" for v in shifts) + " | median |")
    print("|---|" + "---|" * (len(shifts) + 1))
    for name in names:
        its = []
        for dx in shifts:
            d = json.loads((ROOT / "examples" / f"{name}.json").read_text())
            d["final"]["position"][0] += dx
            r = solve(scenario_from_dict(d))
            its.append(f"{r.iterations}" + ("" if r.status == "optimal" else f" ({r.status})"))
        med = statistics.median(int(v.split()[0]) for v in its)
        print(f"| {name} | " + " | ".join(its) + f" | {med:g} |")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", choices=TERRAIN_EXAMPLES, action="append")
    ap.add_argument("--shifts", help="comma-separated goal shifts along x (m): iterations only")
    args = ap.parse_args(argv)
    kernels.warm_up()
    if args.shifts:
        return iterations_over_shifts(args.only or TERRAIN_EXAMPLES, [float(v) for v in args.shifts.split(",")])
    print("| example | flat iterations | flat s | terrain iterations | terrain s | ratio | CPU ratio |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for name in args.only or TERRAIN_EXAMPLES:
        d = json.loads((ROOT / "examples" / f"{name}.json").read_text())
        pair = {"flat": scenario_from_dict(flat_twin(d)), "terrain": scenario_from_dict(d)}
        times = {"flat": [], "terrain": []}
        cpu = {"flat": [], "terrain": []}
        its = {}
        for _ in range(args.repeats):
            for kind, scn in pair.items():
                t, c, r = timed(scn)
                cpu[kind].append(c)
                if r.status != "optimal":
                    print(f"{name} ({kind}): {r.status}: {r.message}", file=sys.stderr)
                times[kind].append(t)
                its[kind] = r.iterations
        tf, tt = statistics.median(times["flat"]), statistics.median(times["terrain"])
        worst = max(worst, tt / tf)
        cr = statistics.median(cpu["terrain"]) / statistics.median(cpu["flat"])
        print(f"| {name} | {its['flat']} | {tf:.2f} | {its['terrain']} | {tt:.2f} | {tt / tf:.2f} | {cr:.2f} |")
    print(f"\nlargest ratio {worst:.2f} (target ≤ 2), median of {args.repeats} interleaved runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
