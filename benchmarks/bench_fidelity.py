"""Euler vs accurate transcription: iterations, time and fidelity against fine RK4.

    python benchmarks/bench_fidelity.py              # examples + other scenarios, 3 repeats, + 20 s trot
    python benchmarks/bench_fidelity.py --repeats 1 --no-long
    python benchmarks/bench_fidelity.py --swing      # only: the examples with swing_height 0.06 m
    python benchmarks/bench_fidelity.py --counts     # only: accurate iterations / factorisations per IPOPT setting
    python benchmarks/bench_fidelity.py --no-long --only bound --only "turn in place"   # the examples + those rows

For every scenario both transcriptions are solved (default settings otherwise), one
after the other in the same process, ``--repeats`` times each; times are medians and
the ratio is accurate / Euler of the medians.  The defects are ``check``'s: each step
integrated by RK4 (20 substeps, forces and feet held) from the plan's state, compared
with the plan's next state — position (mm), rotation (°), body rate (rad/s), the
largest over the steps.  The target for accurate is ≤ 1 mm, 0.1°, 0.01 rad/s at ≤ 2×
the Euler time.  Last, the 20 s trot at dt = 0.01 solved with accurate in a fresh
process (time, iterations, peak resident memory).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_solver import SMALL_ROBOT, VARIETY, _scn, examples, fidelity, long_table  # noqa: E402
from quadruped_gui.trajopt import SolveOptions, solve  # noqa: E402
from quadruped_gui.nlp import kernels  # noqa: E402

kernels.warm_up()  # as the window's solver process and study workers: solves use the compiled kernels

HEAVY_ROBOT = {"mass": 60.0, "body_size": [1.2, 0.6, 0.2],
               "inertia": {"xx": 2.0, "yy": 7.4, "zz": 8.8, "xy": 0, "xz": 0, "yz": 0},
               "feet": {"lf_xy": [0.4, 0.22], "leg_height": 0.45, "lf_to_lh": 0.8, "lf_to_rf": 0.44}}

MORE = [
    lambda: _scn("12 kg robot, pronk, turn 45°", 2, 1, 0.25, 0.05, ["jump"] * 2, (1, 1, 0.3), (1.6, 1.2, 0.3),
                 goal_euler=(45, 0, 0), model=SMALL_ROBOT),
    lambda: _scn("60 kg robot, walk, turn -30°", 3, 1.5, 0.1, 0.05, ["walk"] * 2, (1, 1, 0.55), (1.8, 1.3, 0.55),
                 goal_euler=(-30, 0, 0), model=HEAVY_ROBOT),
    lambda: _scn("pitched and rolled goal (0°, 12°, 10°), trot", 2, 1, 0.25, 0.05, ["trot"] * 2, (1, 1, 0.42),
                 (1.3, 1, 0.40), goal_euler=(0, 12, 10)),
    lambda: _scn("bound 1.5 m at dt 0.1", 2, 1, 0.1, 0.1, ["run"] * 2, (1, 1, 0.42), (2.5, 1, 0.42)),
    # The bounds above start at rest on the hind feet alone (and end on the front feet);
    # this one bounds for its middle second between two seconds on all four feet.
    lambda: _scn("bound 2 m between standing phases", 3, 1, 0.25, 0.05, ["all C", "run", "all C"],
                 (1, 1, 0.42), (3, 1, 0.42)),
]


def scenarios():
    return [(s, "example") for s in examples()] + [(make(), "other") for make in VARIETY + MORE]


def row(scn, repeats: int) -> str:
    runs = {"euler": [], "accurate": []}
    last = {}
    for _ in range(repeats):
        for tr in runs:
            r = solve(scn, SolveOptions(transcription=tr))
            runs[tr].append(r.solve_seconds)
            last[tr] = r
    cells = []
    for tr in runs:
        r = last[tr]
        rep = fidelity(scn, r)
        status = "" if r.status == "optimal" else f" ({r.status})"
        cells.append(f"{r.iterations}{status} | {statistics.median(runs[tr]):.2f} | "
                     f"{1000 * rep.pos_defect.max():.3g} | {rep.rot_defect_deg.max():.3g} | {rep.rate_defect.max():.3g}")
    ratio = statistics.median(runs["accurate"]) / statistics.median(runs["euler"])
    return f"| {scn.name} | {scn.timing.n_knots} | {scn.timing.dt:g} | " + " | ".join(cells) + f" | {ratio:.2f} |"


def table(repeats: int, only: list[str] | None = None):
    print(f"### Euler vs accurate (default settings; median of {repeats} solves each, in one run)\n")
    print("| scenario | K | dt | Euler iterations | Euler s | Euler mm | Euler ° | Euler rad/s "
          "| accurate iterations | accurate s | accurate mm | accurate ° | accurate rad/s | time ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for scn, kind in scenarios():
        if only is None or kind == "example" or any(w.lower() in scn.name.lower() for w in only):
            print(row(scn, repeats), flush=True)
    print()


def table_long():
    long_table("20 s trot at dt = 0.01 (K = 2001), one solve each in a fresh process",
               "transcription", ("euler", "accurate"))


def table_swing(height: float = 0.06):
    from quadruped_gui.files.scenario import load_json, scenario_from_dict
    from quadruped_gui.schedule.swing import swing_runs

    print(f"### Swing height {height:g} m on the examples (one solve each)\n")
    print("| scenario | transcription | status | iterations | s | lowest swing top (m) | iterations without | s without |")
    print("|---|---|---|---|---|---|---|---|")
    for path in sorted((ROOT / "examples").glob("*.json")):
        d = load_json(path)
        plain = scenario_from_dict(d)
        d.setdefault("model", {})["swing_height"] = height
        scn = scenario_from_dict(d)
        for tr in ("euler", "accurate"):
            r = solve(scn, SolveOptions(transcription=tr))
            r0 = solve(plain, SolveOptions(transcription=tr))
            z = r.x[:, 13:].reshape(-1, 4, 3)[:, :, 2]
            runs = swing_runs(r.contact)
            top = min(z[a:b + 1, i].max() for i, a, b in runs) if runs else float("nan")
            print(f"| {scn.name} | {tr} | {r.status} | {r.iterations} | {r.solve_seconds:.2f} | {top:.3f} | "
                  f"{r0.iterations} | {r0.solve_seconds:.2f} |", flush=True)
    print()


#: The accurate solves' IPOPT settings taken away one by one (IPOPT's own defaults).
SETTINGS = [("neither", {"neg_curv_test_tol": 0.0, "mu_min": 1e-11}),
            ("+ neg_curv_test_tol 1e-12", {"mu_min": 1e-11}),
            ("+ mu_min 1e-8 (both, the default)", {})]


def table_counts(with_long: bool = True):
    """Accurate solves with and without their two IPOPT settings: iterations / KKT
    factorisations (IPOPT's detailed log counts the trial factorisations)."""
    import re
    import tempfile

    from quadruped_gui.files.scenario import scenario_from_dict

    from bench_solver import trot

    log = str(Path(tempfile.mkdtemp(prefix="bench_fid.")) / "ipopt.log")
    print("### Accurate solves: iterations / KKT factorisations, one solve each\n")
    print("| scenario | " + " | ".join(name for name, _ in SETTINGS) + " |")
    print("|---" * (len(SETTINGS) + 1) + "|")
    rows = [s for s, _ in scenarios()]
    if with_long:
        rows.append(scenario_from_dict(trot(20.0, 0.01)))
    totals = [[0, 0] for _ in SETTINGS]
    for scn in rows:
        cells = []
        for j, (_, extra) in enumerate(SETTINGS):
            r = solve(scn, SolveOptions(transcription="accurate",
                                        extra_ipopt={**extra, "output_file": log, "file_print_level": 7}))
            nf = sum(int(m) for m in re.findall(r"trial factorizations performed: (\d+)", Path(log).read_text()))
            cells.append(f"{r.iterations} / {nf}" + ("" if r.status == "optimal" else f" ({r.status})"))
            if r.status == "optimal" and scn.timing.n_knots < 2001:
                totals[j][0] += r.iterations
                totals[j][1] += nf
        print(f"| {scn.name} | " + " | ".join(cells) + " |", flush=True)
    print("| all converged rows but the 20 s trot | " + " | ".join(f"{a} / {b}" for a, b in totals) + " |\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", action="store_true",
                    help="only: accurate iterations / factorisations with and without its IPOPT settings")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-long", action="store_true")
    ap.add_argument("--swing", action="store_true")
    ap.add_argument("--only", action="append", metavar="WORDS",
                    help="besides the examples, only the scenarios whose name contains WORDS (repeatable)")
    args = ap.parse_args()
    if args.swing:
        table_swing()
        return
    if args.counts:
        table_counts(not args.no_long)
        return
    table(args.repeats, args.only)
    if not args.no_long:
        table_long()


if __name__ == "__main__":
    main()
