"""Solver benchmark: prints markdown tables (copy them into BENCHMARKS.md).

    python benchmarks/bench_solver.py            # everything (about 10 minutes on 2 cores)
    python benchmarks/bench_solver.py --quick    # 1 repeat, no 20 s trot
    python benchmarks/bench_solver.py --only floor   # Euler: IPOPT's barrier floor against 1e-8 (about 3 minutes)

Tables: (1) every file in examples/ under three settings — the default (exact Hessian,
regularised objective), limited-memory with the same objective, and the report's
setting (limited-memory, zero objective, 100 iterations) — with status, iterations and
the median wall time of the repeats; (2) zero vs regularised objective by RK4 fidelity
(``check``); (3) other robots and motions; (4) cost per Jacobian / Hessian evaluation against K; (5) the 20 s,
dt = 0.01 trot: time, iterations, peak memory (in a child process).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.verify.check import check_result  # noqa: E402
from quadruped_gui.files.results import result_to_dict, validate_result  # noqa: E402
from quadruped_gui.files.scenario import load_scenario, scenario_from_dict  # noqa: E402
from quadruped_gui.srbd import quat_angle, slerp  # noqa: E402
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve  # noqa: E402

SETTINGS = {
    "exact (default)": SolveOptions(),
    "limited-memory": SolveOptions(hessian="limited-memory"),
    "report: LM, zero obj, 100 it": SolveOptions(hessian="limited-memory", objective="zero", max_iter=100),
}


def trot(total_time: float, dt: float) -> dict:
    n = int(round(total_time))
    return {"format": "quadruped-gui/scenario@1", "name": f"trot_{total_time:g}s_dt{dt:g}",
            "timing": {"total_time": total_time, "cycle_period": 1.0, "gait_period": 0.5, "dt": dt},
            "initial": {"position": [1, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
            "final": {"position": [1 + 0.1 * total_time, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
            "presets": ["trot"] * n}


def fidelity(scn, result):
    """``check`` of a solve, through its result file's JSON form."""
    return check_result(validate_result(json.loads(json.dumps(result_to_dict(scn, result)))))


def verdict(rep) -> str:
    return "pass" if rep.passed else "FAIL: " + ", ".join(rep.violated)


def examples():
    return [load_scenario(p) for p in sorted((ROOT / "examples").glob("*.json"))]


def table_examples(repeats: int):
    print("### Examples\n")
    print("| scenario | K | variables | constraints | jac nnz | hess nnz | setting | status | iterations "
          "| median s | check |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for scn in examples():
        for name, opts in SETTINGS.items():
            times, r = [], None
            for _ in range(repeats):
                r = solve(scn, opts)
                times.append(r.solve_seconds)
            rep = fidelity(scn, r)
            print(f"| {scn.name} | {scn.timing.n_knots} | {r.n_variables} | {r.n_constraints} | {r.jac_nnz} | "
                  f"{r.hess_nnz} | {name} | {r.status} | {r.iterations} | {statistics.median(times):.2f} | "
                  f"{verdict(rep)} |", flush=True)
    print()


def table_objective():
    print("### Objective: zero (seed) vs regularised (default), RK4 fidelity of the plan\n")
    print("| scenario | objective | iterations | s | largest rotation defect per step (°) | median (°) "
          "| largest position defect (cm) | largest turn away from the start→goal slerp (°) |")
    print("|---|---|---|---|---|---|---|---|")
    for scn in examples():
        for obj in ("zero", "regularised"):
            r = solve(scn, SolveOptions(objective=obj))
            rep = fidelity(scn, r)
            ref = slerp(r.x[0, 6:10], r.x[-1, 6:10], np.linspace(0.0, 1.0, len(r.x)))
            sway = np.degrees(quat_angle(r.x[:, 6:10], ref)).max()
            print(f"| {scn.name} | {obj} | {r.iterations} | {r.solve_seconds:.2f} | {rep.rot_defect_deg.max():.1f} | "
                  f"{np.median(rep.rot_defect_deg):.2f} | {100 * rep.pos_defect.max():.1f} | {sway:.1f} |", flush=True)
    print()


def table_unit_quaternion():
    print("### The seed's unit-quaternion constraint, redundant with the exponential step\n")
    print("| scenario | unit-norm rows | status | iterations | s | status without | iterations without | s without |")
    print("|---|---|---|---|---|---|---|---|")
    for scn in examples():
        a = solve(scn, SolveOptions(unit_quaternion_constraint=True))
        b = solve(scn, SolveOptions())
        print(f"| {scn.name} | {scn.timing.n_knots - 1} | {a.status} | {a.iterations} | {a.solve_seconds:.2f} | "
              f"{b.status} | {b.iterations} | {b.solve_seconds:.2f} |", flush=True)
    print()


def table_mumps_scaling():
    print("### MUMPS scaling: IPOPT's default, none, and this project's (permuting scaling only)\n")
    settings = {"IPOPT default (7, 77)": {"mumps_permuting_scaling": 7, "mumps_scaling": 77},
                "none (0, 0)": {"mumps_permuting_scaling": 0, "mumps_scaling": 0},
                "default here (7, 0)": {}}
    print("| scenario | K | " + " | ".join(f"{k}: iterations, s" for k in settings) + " |")
    print("|---|---|" + "---|" * len(settings))
    cases = examples() + [VARIETY[4](), scenario_from_dict(trot(8.0, 0.01)),
                          scenario_from_dict(trot(20.0, 0.01))]
    for scn in cases:
        cells = []
        for ex in settings.values():
            r = solve(scn, SolveOptions(extra_ipopt=ex))
            cells.append(f"{r.iterations}{'' if r.status == 'optimal' else ' (' + r.status + ')'}, {r.solve_seconds:.2f}")
        print(f"| {scn.name} | {scn.timing.n_knots} | " + " | ".join(cells) + " |", flush=True)
    print()


def _scn(name, tf, tc, tg, dt, presets, start, goal, start_euler=(0, 0, 0), goal_euler=(0, 0, 0), model=None):
    d = {"format": "quadruped-gui/scenario@1", "name": name,
         "timing": {"total_time": tf, "cycle_period": tc, "gait_period": tg, "dt": dt},
         "initial": {"position": list(start), "euler_zyx_deg": list(start_euler)},
         "final": {"position": list(goal), "euler_zyx_deg": list(goal_euler)}, "presets": presets}
    if model:
        d["model"] = model
    return scenario_from_dict(d)


SMALL_ROBOT = {"mass": 12.0, "body_size": [0.6, 0.3, 0.1],
               "inertia": {"xx": 0.1, "yy": 0.37, "zz": 0.45, "xy": 0, "xz": 0, "yz": 0},
               "feet": {"lf_xy": [0.2, 0.1], "leg_height": 0.25, "lf_to_lh": 0.4, "lf_to_rf": 0.2}}
VARIETY = [
    lambda: _scn("12 kg robot, trot, turn 60°", 3, 1, 0.25, 0.05, ["trot"] * 3, (1, 1, 0.3), (1.8, 1.4, 0.3),
                 goal_euler=(60, 0, 0), model=SMALL_ROBOT),
    lambda: _scn("Mars gravity 3.71, walk", 3, 1.5, 0.1, 0.05, ["walk"] * 2, (1, 1, 0.42), (1.6, 1, 0.42),
                 model={"gravity": 3.71}),
    lambda: _scn("Moon gravity 1.62, pronk", 2, 1, 0.25, 0.05, ["jump"] * 2, (1, 1, 0.42), (2, 1, 0.42),
                 model={"gravity": 1.62}),
    lambda: _scn("turn in place 180°, trot", 3, 1, 0.25, 0.05, ["trot"] * 3, (1, 1, 0.42), (1, 1, 0.42),
                 goal_euler=(180, 0, 0)),
    lambda: _scn("bound 2 m", 2, 1, 0.25, 0.05, ["run"] * 2, (1, 1, 0.42), (3, 1, 0.42)),
    lambda: _scn("pronk 1 m", 2, 1, 0.25, 0.05, ["jump"] * 2, (1, 1, 0.42), (2, 1, 0.42)),
    lambda: _scn("tilted goal (10°, 8°, -6°)", 2, 1, 0.25, 0.05, ["trot"] * 2, (1, 1, 0.42), (1.2, 1, 0.40),
                 goal_euler=(10, 8, -6)),
    lambda: _scn("10 s walk, turn 90°", 10, 2, 0.25, 0.05, ["walk"] * 5, (1, 1, 0.42), (3, 3, 0.42),
                 goal_euler=(90, 0, 0)),
    lambda: _scn("8 s trot at dt 0.02", 8, 1, 0.5, 0.02, ["trot"] * 8, (1, 1, 0.42), (3, 2, 0.42),
                 goal_euler=(-45, 0, 0)),
]


def table_variety():
    print("### Other scenarios (default settings)\n")
    print("| scenario | K | variables | status | iterations | s | check | largest rotation defect (°) |")
    print("|---|---|---|---|---|---|---|---|")
    for make in VARIETY:
        scn = make()
        r = solve(scn)
        rep = fidelity(scn, r)
        print(f"| {scn.name} | {scn.timing.n_knots} | {r.n_variables} | {r.status} | {r.iterations} | "
              f"{r.solve_seconds:.2f} | {verdict(rep)} | "
              f"{rep.rot_defect_deg.max():.1f} |", flush=True)
    print()


def table_eval_cost():
    print("### Cost per evaluation (median of 20, ms) against K\n")
    print("| K | variables | jac nnz | hess nnz | constraints ms | jacobian ms | hessian ms | jacobian µs/knot "
          "| hessian µs/knot |")
    print("|---|---|---|---|---|---|---|---|---|")
    for total, dt in ((1.0, 0.01), (5.0, 0.01), (20.0, 0.01)):
        scn = scenario_from_dict(trot(total, dt))
        nlp = QuadrupedNLP(scn)
        z = nlp.initial_guess()
        lam = np.random.default_rng(0).standard_normal(nlp.m)

        def med(fn):
            ts = []
            for _ in range(20):
                t = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t)
            return 1000 * statistics.median(ts)
        c = med(lambda: nlp.constraints(z))
        j = med(lambda: nlp.jacobian(z))
        h = med(lambda: nlp.hessian(z, lam, 1.0))
        print(f"| {nlp.K} | {nlp.n} | {nlp.jac.nnz} | {nlp.hess.nnz} | {c:.2f} | {j:.2f} | {h:.2f} | "
              f"{1000 * j / nlp.K:.1f} | {1000 * h / nlp.K:.1f} |", flush=True)
    print()


_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
from quadruped_gui.files.scenario import scenario_from_dict
from quadruped_gui.trajopt import SolveOptions, solve
from quadruped_gui.nlp import kernels  # noqa: E402

kernels.warm_up()  # as the window's solver process and study workers: solves use the compiled kernels
scn = scenario_from_dict(json.loads(sys.argv[2]))
r = solve(scn, SolveOptions(**json.loads(sys.argv[3])))
print(json.dumps({"status": r.status, "iterations": r.iterations, "seconds": r.solve_seconds,
                  "n": r.n_variables, "m": r.n_constraints, "viol": r.max_violation,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def long_table(title: str, option: str, values) -> None:
    """The 20 s trot at dt 0.01 solved once per value of one ``SolveOptions`` keyword,
    each in a fresh process (so the peak memory is that solve's)."""
    print(f"### {title}\n")
    print(f"| {option} | variables | constraints | status | iterations | wall s | largest violation | peak memory MB |")
    print("|---|---|---|---|---|---|---|---|")
    for value in values:
        p = subprocess.run([sys.executable, "-c", _CHILD, str(ROOT), json.dumps(trot(20.0, 0.01)),
                            json.dumps({option: value})], capture_output=True, text=True)
        if p.returncode != 0:
            print(f"| {value} | failed: {p.stderr.strip().splitlines()[-1]} |")
            continue
        d = json.loads(p.stdout.strip().splitlines()[-1])
        print(f"| {value} | {d['n']} | {d['m']} | {d['status']} | {d['iterations']} | {d['seconds']:.1f} | "
              f"{d['viol']:.1e} | {d['peak_mb']:.0f} |", flush=True)
    print()


def table_long():
    long_table("Scale: 20 s trot at dt = 0.01 (K = 2001), one solve each in a fresh process",
               "hessian", ("exact", "limited-memory"))


def _ex_at(name: str, dt: float):
    d = json.loads((ROOT / "examples" / f"{name}.json").read_text())
    d["timing"]["dt"], d["name"] = dt, f"{name} at dt {dt:g}"
    return scenario_from_dict(d)


#: Longer horizons for the barrier floor's table (besides the examples and VARIETY).
LONG = [
    lambda: _scn("5 s walk at dt 0.025, turn 30°", 5, 1, 0.25, 0.025, ["walk"] * 5, (1, 1, 0.42), (2.5, 1.3, 0.42),
                 goal_euler=(30, 0, 0)),
    lambda: _scn("4 s bound between stands, dt 0.025", 4, 1, 0.25, 0.025, ["all C", "run", "run", "all C"],
                 (1, 1, 0.42), (3.5, 1, 0.42)),
    lambda: _scn("20 s walk, turn 45°", 20, 1, 0.25, 0.05, ["walk"] * 20, (1, 1, 0.42), (6, 2, 0.42),
                 goal_euler=(45, 0, 0)),
    lambda: _scn("6 s trot at dt 0.025, turn 90°", 6, 1, 0.25, 0.025, ["trot"] * 6, (1, 1, 0.42), (2.5, 2.5, 0.42),
                 goal_euler=(90, 0, 0)),
    lambda: _ex_at("jump", 0.01), lambda: _ex_at("pace", 0.025), lambda: _ex_at("trot_run", 0.025),
    lambda: _ex_at("walk", 0.025), lambda: _ex_at("run", 0.025),
    lambda: scenario_from_dict(trot(5.0, 0.01)), lambda: scenario_from_dict(trot(20.0, 0.01)),
]


def table_floor():
    """Euler solves with IPOPT's barrier floor (mu_min 1e-11) and with 1e-8, which
    ``solve`` sets above ``LONG_HORIZON_KNOTS`` knots: iterations, status, seconds."""
    from quadruped_gui.nlp.problem import LONG_HORIZON_KNOTS

    print("### Euler: IPOPT's barrier floor against 1e-8, one solve each\n")
    print("| scenario | K | mu_min 1e-11: iterations, s | mu_min 1e-8: iterations, s | the default |")
    print("|---|---|---|---|---|")
    rows = examples() + [make() for make in VARIETY + LONG]
    for scn in rows:
        cells = []
        for floor in (1e-11, 1e-8):
            r = solve(scn, SolveOptions(extra_ipopt={"mu_min": floor}))
            cells.append(f"{r.iterations}{'' if r.status == 'optimal' else ' (' + r.status + ')'}, {r.solve_seconds:.2f}")
        default = "1e-8" if scn.timing.n_knots > LONG_HORIZON_KNOTS else "1e-11"
        print(f"| {scn.name} | {scn.timing.n_knots} | {cells[0]} | {cells[1]} | {default} |", flush=True)
    print()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=("examples", "objective", "unitq", "mumps", "variety", "cost", "long", "floor"))
    args = ap.parse_args()
    parts = {"examples": lambda: table_examples(1 if args.quick else 3), "objective": table_objective,
             "unitq": table_unit_quaternion, "mumps": table_mumps_scaling, "variety": table_variety, "cost": table_eval_cost, "long": table_long,
             "floor": table_floor}
    for name, fn in parts.items():
        if args.only and name != args.only:
            continue
        if args.quick and name in ("long", "mumps", "floor"):
            continue
        fn()


if __name__ == "__main__":
    main()
