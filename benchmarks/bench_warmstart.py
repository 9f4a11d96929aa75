"""Warm start benchmark: re-solve after a small edit, cold vs warm from the previous plan.

    python benchmarks/bench_warmstart.py              # the five examples, median of 3
    python benchmarks/bench_warmstart.py --repeats 1 --only jump

For each example: solve it (the "previous plan", written to and read back from a
result file, so the multipliers make the round trip), then apply one edit — the goal
moved 0.1 m along x, the goal turned 10° in yaw, or one grid cell flipped (the LF
leg's middle slot) — and solve the edited scenario cold (from the initial guess) and
warm (``solve(..., warm_start=previous)``); a fourth edit, dt halved, puts the plan
on other knots.  Where the edit changed the constraint rows (the grid cell, dt) the
warm start is the plan alone; the last column solves it again with the old
multipliers mapped onto the new rows (``warmstart.prepare(..., map_multipliers=True)``).
Times are medians of the repeats; "check" is ``quadruped-gui check`` on the warm
result.

A second table changes one solver setting instead: the transcription (an Euler plan
as the start of an accurate solve, and the other way round: the knots and contacts
stay, the dynamics rows differ, so the warm start is the plan alone; its last column
keeps the old multipliers where a group's rows are as many, what the warm start did
before), the seed's unit-norm rows, the Hessian, the objective (there the last column
is the plan alone).

A third table edits the robot (friction, mass, inertia, force limit, leg height): the
rows stay, and the multipliers come along unless the plan's forces leave the new
friction pyramids; its last column keeps them anyway.

    python benchmarks/bench_warmstart.py --settings
    python benchmarks/bench_warmstart.py --robot
    python benchmarks/bench_warmstart.py --goal-sweep [--mus 1e-9,1e-4]

A fourth table (iterations only) moves or turns the goal by several amounts, and
compares the plan alone and warm starts at several initial barrier parameters.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.verify.check import check_result  # noqa: E402
from quadruped_gui.files.results import result_to_dict, validate_result  # noqa: E402
from quadruped_gui.files.scenario import scenario_from_dict  # noqa: E402
from quadruped_gui.nlp import warmstart  # noqa: E402
from quadruped_gui.srbd import NU, NX  # noqa: E402
from quadruped_gui.trajopt import WARM_START_OPTIONS, QuadrupedNLP, SolveOptions, solve  # noqa: E402
from quadruped_gui.nlp import kernels  # noqa: E402

kernels.warm_up()  # as the window's solver process and study workers: solves use the compiled kernels


def edits(d: dict) -> dict:
    """The three edits of a scenario file's dict."""
    goal = copy.deepcopy(d)
    goal["final"]["position"][0] += 0.1
    turn = copy.deepcopy(d)
    turn["final"]["euler_zyx_deg"][0] += 10.0
    cell = copy.deepcopy(d)
    rows = scenario_from_dict(d).grid.to_strings()
    r = list(rows[0])
    j = len(r) // 2
    r[j] = "S" if r[j] == "C" else "C"
    cell.pop("presets", None)
    cell["gait"] = ["".join(r)] + rows[1:]
    return {"goal moved 0.1 m": goal, "goal turned 10°": turn, "one grid cell": cell}


def other_knots(d: dict) -> dict:
    """The edit onto other knots (not among the issue's three): dt halved."""
    e = copy.deepcopy(d)
    e["timing"]["dt"] /= 2.0
    return {"dt halved": e}


TARGET_EDITS = ("goal moved 0.1 m", "goal turned 10°", "one grid cell")


def previous_result(scn, options=SolveOptions()) -> dict:
    """The "previous plan": ``scn`` solved with ``options``, its result as read from a file."""
    return json.loads(json.dumps(result_to_dict(scn, solve(scn, options))))


def passed(scn, r) -> bool:
    return check_result(validate_result(json.loads(json.dumps(result_to_dict(scn, r))))).passed


def example_dicts(args):
    """The scenario file dicts of the examples (those named by ``--only``, if given)."""
    for path in sorted((ROOT / "examples").glob("*.json")):
        d = json.loads(path.read_text())
        if not args.only or d["name"] in args.only:
            yield d


def header(edit: str, last: str) -> None:
    print(f"| example | {edit} | cold: status, iterations, median s | warm: status, iterations, median s "
          f"| warm / cold time | warm check | {last}: status, iterations |")
    print("|---|---|---|---|---|---|---|")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--settings", action="store_true",
                    help="only the second table: warm starts after a change of one solver setting")
    ap.add_argument("--robot", action="store_true",
                    help="only the third table: warm starts after an edit of the robot")
    ap.add_argument("--goal-sweep", action="store_true",
                    help="only the fourth table: 13 goal edits per example, iterations at each warm barrier")
    ap.add_argument("--mus", default="1e-9,1e-6,1e-4,1e-3",
                    help="--goal-sweep: the warm start's initial barrier parameters to compare")
    args = ap.parse_args()
    if args.goal_sweep:
        goal_sweep(args)
        return
    if args.settings:
        setting_changes(args)
        return
    if args.robot:
        robot_edits(args)
        return
    header("edit", "warm with mapped multipliers")
    ratios = []
    for d in example_dicts(args):
        base = scenario_from_dict(d)
        previous = previous_result(base)
        for name, e in {**edits(d), **other_knots(d)}.items():
            scn = scenario_from_dict(e)
            cold, warm, tc, tw = cold_and_warm(scn, SolveOptions(), previous, args.repeats)
            if name in TARGET_EDITS:
                ratios.append(tw / tc)
            print(other_row(d["name"], name, scn, cold, warm, tc, tw, mapped_start(previous, scn)), flush=True)
    if ratios:
        print(f"\nwarm / cold over the three edits of the aim: median {statistics.median(ratios):.2f}, "
              f"largest {max(ratios):.2f}")


def kept_multipliers(previous, nlp):
    """The warm start as it was before a change of transcription counted as a change of
    rows: the plan, with the old multipliers of every group whose rows are as many."""
    plan = warmstart.prepare(previous, nlp)
    src = warmstart._source(previous)
    mult = src["multipliers"]
    lam = np.zeros(nlp.m)
    for off, g in zip(nlp.offsets, nlp.groups):
        old = mult["constraints"].get(g.name)
        if old is not None and len(old) == g.n:
            lam[off:off + g.n] = old
    t, n_xu = src["t"], nlp.lay.n_xu  # bound multipliers of the states and forces, as before
    n_xu_old = NX * len(t) + NU * (len(t) - 1)
    pad = np.zeros(nlp.n - n_xu)
    z_l, z_u = (np.concatenate([warmstart.map_bound_multipliers(t, np.asarray(mult[k], float)[:n_xu_old], t,
                                                                bound[:n_xu]), pad])
                for k, bound in (("lower", nlp.lb), ("upper", nlp.ub)))
    return warmstart.WarmStart(plan.x, plan.u, lam=lam, z_l=z_l, z_u=z_u, mid=plan.mid)


def cold_and_warm(scn, options, previous, repeats):
    """(cold result, warm result, median cold s, median warm s), solved in turn."""
    cold_t, warm_t = [], []
    for _ in range(repeats):  # interleaved
        cold = solve(scn, options)
        warm = solve(scn, options, warm_start=previous)
        cold_t.append(cold.solve_seconds)
        warm_t.append(warm.solve_seconds)
    return cold, warm, statistics.median(cold_t), statistics.median(warm_t)


def mapped_start(previous, scn) -> str:
    """The last cell of the edit tables: "(the same start)" where the warm start keeps
    the multipliers, else the status and iterations of a warm solve with them mapped
    anyway (``warmstart.prepare(..., map_multipliers=True)``)."""
    nlp = QuadrupedNLP(scn)
    if warmstart.prepare(previous, nlp).has_multipliers:
        return "(the same start)"
    m = solve(scn, warm_start=warmstart.prepare(previous, nlp, map_multipliers=True))
    return f"{m.status}, {m.iterations}"


def other_row(name, edit, scn, cold, warm, tc, tw, other) -> str:
    return (f"| {name} | {edit} | {cold.status}, {cold.iterations}, {tc:.3f} | {warm.status}, {warm.iterations}, "
            f"{tw:.3f} | {tw / tc:.2f} | {'pass' if passed(scn, warm) else 'FAIL'} | {other} |")


#: changes of one solver setting: (label, the previous solve's options, the new solve's)
SETTING_CHANGES = (
    ("euler → accurate", SolveOptions(transcription="euler"), SolveOptions(transcription="accurate")),
    ("accurate → euler", SolveOptions(transcription="accurate"), SolveOptions(transcription="euler")),
    ("unit-norm rows on", SolveOptions(), SolveOptions(unit_quaternion_constraint=True)),
    ("unit-norm rows off", SolveOptions(unit_quaternion_constraint=True), SolveOptions()),
    ("Hessian exact → limited-memory", SolveOptions(), SolveOptions(hessian="limited-memory")),
    ("Hessian limited-memory → exact", SolveOptions(hessian="limited-memory"), SolveOptions()),
    ("objective regularised → zero", SolveOptions(), SolveOptions(objective="zero")),
    ("objective zero → regularised", SolveOptions(objective="zero"), SolveOptions()),
)


def setting_changes(args):
    """The same scenario solved again after one solver setting changed.  The last column
    is the start the warm one is not: the plan alone where the multipliers come along,
    and for a change of transcription the old start, with the multipliers of every group
    whose rows are as many kept."""
    header("setting changed", "the other start (plan alone, or the old multipliers kept)")
    for d in example_dicts(args):
        scn = scenario_from_dict(d)
        for label, old, new in SETTING_CHANGES:
            previous = previous_result(scn, old)
            cold, warm, tc, tw = cold_and_warm(scn, new, previous, args.repeats)
            nlp = QuadrupedNLP(scn, new)
            plan = warmstart.prepare(previous, nlp)
            if plan.has_multipliers:
                other = solve(scn, new, warm_start=warmstart.WarmStart(plan.x, plan.u, mid=plan.mid))
                what = "plan alone"
            else:
                other = solve(scn, new, warm_start=kept_multipliers(previous, nlp))
                what = "kept"
            print(other_row(d["name"], label, scn, cold, warm, tc, tw,
                            f"{what}: {other.status}, {other.iterations}"), flush=True)


#: edits of the robot (same rows; factors of the example's own values)
ROBOT_EDITS = {"friction μ × 0.7": ("friction", 0.7), "friction μ × 1.3": ("friction", 1.3),
               "mass × 1.1": ("mass", 1.1), "Ixx × 1.5": ("ixx", 1.5),
               "force limit 10 → 3 m g": ("force_limit_factor", 0.3), "leg height × 0.9": ("leg_height", 0.9)}


def robot_edits(args):
    from quadruped_gui.errors import InputError
    from quadruped_gui.model.fields import model_from_values, model_to_dict, model_values
    header("edit", "warm with the multipliers kept")
    for d in example_dicts(args):
        base = scenario_from_dict(d)
        previous = previous_result(base)
        values = model_values(base.model)
        for label, (key, factor) in ROBOT_EDITS.items():
            e = copy.deepcopy(d)
            e["model"] = model_to_dict(model_from_values({**values, key: values[key] * factor}))
            try:
                scn = scenario_from_dict(e)
                QuadrupedNLP(scn)  # (its checks: the poses within the legs' reach)
            except InputError as err:  # e.g. a pose out of the shorter legs' reach
                print(f"| {d['name']} | {label} | not a valid scenario: {err} | | | | |")
                continue
            cold, warm, tc, tw = cold_and_warm(scn, SolveOptions(), previous, args.repeats)
            print(other_row(d["name"], label, scn, cold, warm, tc, tw, mapped_start(previous, scn)), flush=True)


def moved_goal(d: dict, axis: int | None, delta: float) -> dict:
    """``d`` with its goal moved ``delta`` m along ``axis`` (0, 1, 2), or turned ``delta``
    degrees in yaw (``axis`` None)."""
    e = copy.deepcopy(d)
    if axis is None:
        e["final"]["euler_zyx_deg"][0] += delta
    else:
        e["final"]["position"][axis] += delta
    return e


#: goal edits of several sizes (m along x, y, z; degrees of yaw)
GOAL_SWEEP = {"x + 0.05": (0, 0.05), "x + 0.1": (0, 0.1), "x + 0.2": (0, 0.2), "x + 0.3": (0, 0.3),
              "x − 0.2": (0, -0.2), "y + 0.1": (1, 0.1), "y + 0.3": (1, 0.3), "z + 0.03": (2, 0.03),
              "z − 0.05": (2, -0.05), "yaw + 5°": (None, 5.0), "yaw + 10°": (None, 10.0),
              "yaw + 20°": (None, 20.0), "yaw − 30°": (None, -30.0)}


def goal_sweep(args):
    """Iterations after goal edits of several sizes: cold, the plan alone, and warm (plan
    and multipliers) with the initial barrier parameter and warm-start pushes at each
    value of ``--mus``; then, per column, the total and how the counts compare with cold."""
    mus = [float(v) for v in args.mus.split(",")]
    cols = ["cold", "plan alone"] + [f"warm, μ {m:g}" for m in mus]
    print("| example | goal edit | " + " | ".join(cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    rows = []
    for d in example_dicts(args):
        base = scenario_from_dict(d)
        previous = previous_result(base)
        for label, (axis, delta) in GOAL_SWEEP.items():
            scn = scenario_from_dict(moved_goal(d, axis, delta))
            plan = warmstart.prepare(previous, QuadrupedNLP(scn))
            runs = [solve(scn), solve(scn, warm_start=warmstart.WarmStart(plan.x, plan.u, mid=plan.mid))]
            for mu in mus:
                extra = {k: mu for k in WARM_START_OPTIONS if k != "warm_start_init_point"}
                runs.append(solve(scn, SolveOptions(extra_ipopt=extra), warm_start=previous))
            counts = [r.iterations if r.converged else None for r in runs]
            rows.append(counts)
            print(f"| {d['name']} | {label} | " + " | ".join("failed" if c is None else str(c) for c in counts) + " |",
                  flush=True)
    print()
    cold = [r[0] for r in rows]
    for j, name in enumerate(cols[1:], start=1):
        ok = [(r[j], c) for r, c in zip(rows, cold) if r[j] is not None and c is not None]
        ratios = [a / c for a, c in ok]
        print(f"{name}: {sum(a for a, _ in ok)} iterations over {len(ok)} converged edits (cold {sum(c for _, c in ok)}), "
              f"{sum(a > c for a, c in ok)} above cold, {sum(x <= 0.3 for x in ratios)} at 30 % or less, "
              f"median {statistics.median(ratios):.2f}, largest {max(ratios):.2f}; "
              f"{len(rows) - len(ok)} not converged")


if __name__ == "__main__":
    main()
