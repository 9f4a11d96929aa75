"""Study and gait-search benchmark: prints markdown tables (copy them into BENCHMARKS.md).

    python benchmarks/bench_study.py                 # both parts, 3 repeats (about 15 minutes on 2 cores)
    python benchmarks/bench_study.py --part sweep --repeats 1
    python benchmarks/bench_study.py --part search --budget 48

Part 1, a 48-candidate study (walk.json with 2 move types × 2 gait periods × 3 goals × 4
masses):
the candidates solved one after another in this process with ``trajopt.solve`` alone
(the reference), then by the study runner on a local pool of 1 and of 2 worker
processes and on a local Dask cluster of 2 worker processes (``distributed.LocalCluster``,
one thread each).  Wall time is the median of the repeats; speed-up is against the
reference; overhead per candidate is ``(wall · workers − Σ solve_seconds) / 48``: what
the runner adds to IPOPT's time per candidate (forking, the RK4 check, transfers, idle
workers at the end).

Part 1b, the runner's own cost per candidate, measured step by step in one process:
``solve`` alone, the RK4 check, a whole candidate in a forked child, an empty task.

Part 2, the gait search on the five examples: the objective of the example as given,
the best the search finds within ``--budget`` solves, and after how many solves it
first beat the given gait.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.studies.batch import LocalPool, Runner  # noqa: E402
from quadruped_gui.studies.gait_search import search  # noqa: E402
from quadruped_gui.files.scenario import load_scenario, scenario_from_dict  # noqa: E402
from quadruped_gui.studies.study import study_from_dict, run_study  # noqa: E402
from quadruped_gui.trajopt import SolveOptions, solve  # noqa: E402

STUDY = {"format": "quadruped-gui/study@1", "name": "bench48", "base": "walk.json",
         "vary": {"presets": ["walk", "trot"], "timing.gait_period": [0.1, 0.3],
                  "final.position.0": [2.5, 3.0, 3.5], "model.mass": [25, 30.42, 35, 40]},
         "timeout": 120}


def reference(study) -> float:
    t0 = time.perf_counter()
    for c in study.candidates():
        solve(scenario_from_dict(c.scenario), SolveOptions(**c.scenario.get("solver", {})))
    return time.perf_counter() - t0


def timed(study, make_executor, warm=True):
    runner = Runner(make_executor=make_executor)
    try:
        if warm:  # start the workers (and their imports) before the clock
            run_study(study_from_dict({**STUDY, "vary": {"presets": ["trot", "trot"]}}, ROOT / "examples"), runner)
        t0 = time.perf_counter()
        rows, _ = run_study(study, runner)
        wall = time.perf_counter() - t0
    finally:
        runner.close()
    return wall, rows


def part_sweep(repeats: int) -> None:
    from distributed import Client, LocalCluster

    study = study_from_dict(STUDY, ROOT / "examples")
    n = len(study)
    print(f"### A {n}-candidate study\n")
    print(f"Study: {STUDY['base']} × " + " × ".join(f"{k} {v}" for k, v in STUDY["vary"].items())
          + f"; {repeats} repeat(s), median wall time; {os.cpu_count()} cores.\n")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    setups = [("in-process loop of solve() (reference)", 1, None),
              ("local pool, 1 worker", 1, lambda: LocalPool(1)),
              ("local pool, 2 workers", 2, lambda: LocalPool(2)),
              ("Dask LocalCluster, 2 workers × 1 thread", 2, lambda: client.get_executor(pure=False))]
    walls = {name: [] for name, _, _ in setups}
    sums = {name: [] for name, _, _ in setups}
    statuses = None
    loads = []
    for _ in range(repeats):
        for name, workers, make in setups:
            if make is None:
                walls[name].append(reference(study))
                loads.append(os.getloadavg()[0])
                continue
            wall, rows = timed(study, make)
            walls[name].append(wall)
            loads.append(os.getloadavg()[0])
            sums[name].append(sum(r["solve_seconds"] for r in rows if r["solve_seconds"] == r["solve_seconds"]))
            counts = {}
            for r in rows:
                counts[r["status"]] = counts.get(r["status"], 0) + 1
            statuses = counts
            print(f"  ({name}: {wall:.1f} s)", file=sys.stderr, flush=True)
    client.close()
    cluster.close()
    ref = statistics.median(walls[setups[0][0]])
    print("| runner | workers | wall s (median) | runs | speed-up vs reference | Σ solve s | overhead per candidate s |")
    print("|---|---|---|---|---|---|---|")
    for name, workers, make in setups:
        w = statistics.median(walls[name])
        runs = ", ".join(f"{x:.1f}" for x in walls[name])
        if make is None:
            print(f"| {name} | 1 | {w:.1f} | {runs} | 1.00 | – | – |")
            continue
        s = statistics.median(sums[name])
        over = (w * workers - s) / n
        print(f"| {name} | {workers} | {w:.1f} | {runs} | {ref / w:.2f} | {s:.1f} | {over:.2f} |")
    print(f"\nRow statuses: {', '.join(f'{k} {v}' for k, v in sorted(statuses.items()))}. "
          f"Load average (1 min) after each measurement: {min(loads):.1f} to {max(loads):.1f} "
          f"on {os.cpu_count()} cores.\n", flush=True)


def part_overhead(repeats: int) -> None:
    """What the runner adds to one candidate, measured directly (robust to a busy machine:
    each figure is a median of single-core steps)."""
    from quadruped_gui.studies.batch import Task, execute, solve_candidate
    from quadruped_gui.verify.check import check_result
    from quadruped_gui.files.results import result_to_dict, validate_result

    study = study_from_dict(STUDY, ROOT / "examples")
    cands = study.candidates()[: max(6, repeats * 2)]
    t_solve, t_check, t_cand, t_fork = [], [], [], []
    for c in cands:
        scn = scenario_from_dict(c.scenario)
        t0 = time.perf_counter()
        r = solve(scn)
        t_solve.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        check_result(validate_result(result_to_dict(scn, r)))
        t_check.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        execute(solve_candidate, Task(c.index, c.scenario, 120))
        t_cand.append(time.perf_counter() - t0)
    for _ in range(20):
        t0 = time.perf_counter()
        execute(_noop, Task(0, {}, 10))
        t_fork.append(time.perf_counter() - t0)
    med = statistics.median
    print("### What the runner adds per candidate\n")
    print(f"Medians over {len(cands)} candidates of the study (20 for the empty task), one process:\n")
    print("| step | median s |")
    print("|---|---|")
    print(f"| solve() alone | {med(t_solve):.3f} |")
    print(f"| RK4 check of the result (for the CSV's defect columns) | {med(t_check):.3f} |")
    print(f"| a whole candidate in a forked child (solve, check, answer) | {med(t_cand):.3f} |")
    print(f"| an empty task in a forked child (fork, pipe, wait) | {med(t_fork):.4f} |\n", flush=True)


def _noop(task):
    from quadruped_gui.studies.batch import row
    return row("optimal")


def part_search(budget: int, workers: int) -> None:
    print(f"### Gait search on the examples (budget {budget} solves, {workers} local workers, score objective)\n")
    print("| example | gaits in the space | given gait | given objective | best found | best objective "
          "| solves to beat the given | solves | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path in sorted((ROOT / "examples").glob("*.json")):
        scn = load_scenario(path)
        order = []

        def progress(done, budget_, best, order=order):
            order.append(None if best is None else best.score)

        with Runner(workers=workers) as runner:
            res = search(scn, budget=budget, runner=runner, progress=progress, seed=0)
        given = res.given
        g_score = given.score if given is not None else None
        first = next((i + 1 for i, s in enumerate(order) if s is not None and g_score is not None
                      and s < g_score - 1e-12), None)
        best = res.best
        given_txt = f"{g_score:.4g}" if g_score is not None else (given.summary["status"] if given else "–")
        gait = ", ".join(given.presets) if given and given.presets else "grid"
        print(f"| {scn.name} | {res.space} | {gait} @ {scn.timing.gait_period:g} s | {given_txt} | "
              f"{best.label() if best else '–'} | {best.score:.4g} | {first if first else 'not within budget'} | "
              f"{res.evaluated} | {res.seconds:.0f} |", flush=True)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("sweep", "overhead", "search", "all"), default="all")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=int, default=48)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    if a.part in ("sweep", "all"):
        part_sweep(a.repeats)
    if a.part in ("overhead", "all"):
        part_overhead(a.repeats)
    if a.part in ("search", "all"):
        part_search(a.budget, a.workers)


if __name__ == "__main__":
    main()
