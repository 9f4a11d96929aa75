"""Gait search: the move type of every cycle and the gait period that give the best plan.

The search space of a scenario with ``n`` cycles: a preset of ``gait.PRESETS`` per cycle
and a gait period among ``gait.offered_gait_periods(cycle_period)`` that ``dt`` divides
(``gait_space``).  Gaits that can never come to rest (no contact at all, or every foot
in the air in the last slot) are skipped without a solve, and so are gaits whose knot
contact schedule equals one already solved (the same problem: a preset's phases land
on the same knots for several gait periods, e.g. a trot at 0.1, 0.25 and 0.5 s slots of
a 1 s cycle).

The search is the cross-entropy method (Rubinstein; as used for gait sequences over
trajectory optimisation): independent categorical distributions, one per cycle over
the presets and one over the gait periods, start uniform.  Each round samples a batch
of distinct, not yet solved gaits, solves them in parallel (``batch.Runner``: local
processes or a Dask cluster), and moves every distribution toward the frequencies in
the elite — the best ``elite_fraction`` of all converged gaits so far — with
``smoothing`` and a floor that keeps every choice possible.  When sampling stops
finding new gaits, the most probable unsolved ones are taken in order, so a small
space is eventually enumerated.  The scenario as given is solved first, so the
outcome says whether the search beat it.

Scores (lower is better; only converged plans have one):

* ``objective``: the solver's objective (the regulariser of ``trajopt``);
* ``effort``: ``dt Σ |f / m g|² / t_f``, the mean squared contact force in weights;
* ``fidelity``: the worst RK4 position defect per step in cm plus the worst rotation
  defect per step in degrees (``check``), i.e. how far the plan is from physics.  Only
  this score runs the RK4 check on every candidate (it costs about as much as a small
  solve); the others leave the defect fields NaN.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import InputError
from ..schedule.gait import PRESETS, offered_gait_periods, preset_cycle, whole_ratio
from ..files.scenario import Scenario, scenario_from_dict

SCORES = ("objective", "effort", "fidelity")
CONVERGED = ("optimal", "acceptable")


def score_of(summary: dict, score: str = "objective") -> float | None:
    """The score of a result row (``batch.ROW_FIELDS``), None unless it converged."""
    if summary.get("status") not in CONVERGED:
        return None
    if score == "objective":
        v = summary["objective"]
    elif score == "effort":
        v = summary["effort"]
    elif score == "fidelity":
        v = 100.0 * summary["max_pos_defect_m"] + summary["max_rot_defect_deg"]
    else:
        raise InputError(f"--score: expected one of {', '.join(SCORES)}, got {score!r}")
    v = float(v)
    return v if math.isfinite(v) else None


def gait_space(scenario: Scenario) -> tuple[int, tuple[str, ...], list[float]]:
    """``(cycles, presets, gait periods)`` of the search for ``scenario``'s timing."""
    t = scenario.timing
    periods = [g for g in offered_gait_periods(t.cycle_period) if whole_ratio(g, t.dt)]
    return t.n_cycles, PRESETS, periods


def gait_scenario_dict(scenario: Scenario, presets, gait_period: float) -> dict:
    """The scenario file's dict of ``scenario`` with one preset per cycle and this gait period."""
    d = scenario.to_dict(portable=True)  # solved in other processes: a robot file by its absolute path
    d.pop("gait", None)
    d["presets"] = list(presets)
    d["timing"] = dict(d["timing"], gait_period=float(gait_period))
    return d


@dataclass
class Ranked:
    """A solved gait: ``presets`` per cycle (None: the scenario's own grid as given),
    ``gait_period`` s, its ``score`` (None unless converged), the result row ``summary``
    (status, iterations, objective, solve_seconds, violations, defects, effort) and,
    for the best few, ``result`` (the result file's dict)."""

    scenario: Scenario
    presets: tuple | None
    gait_period: float
    score: float | None
    summary: dict
    given: bool = False
    result: dict | None = None

    def label(self) -> str:
        gait = "the given grid" if self.presets is None else ", ".join(self.presets)
        return f"{gait} @ {self.gait_period:g} s"


@dataclass
class SearchResult:
    """``ranked``: converged gaits, best first; ``given``: the scenario as given (solved
    first); ``evaluated``: solves run; ``space``: how many gaits there are; ``stopped``."""

    ranked: list
    given: Ranked | None
    evaluated: int
    space: int
    stopped: bool
    score: str = "objective"
    seconds: float = 0.0
    rounds: list = field(default_factory=list)  # (solves so far, best score so far) per round

    @property
    def best(self) -> Ranked | None:
        return self.ranked[0] if self.ranked else None


def _schedule(scenario: Scenario) -> bytes:
    """The knot contact schedule (K × 4): two gaits with the same one are the same NLP
    (e.g. a trot at 0.1, 0.25 and 0.5 s slots of a 1 s cycle)."""
    return scenario.grid.knot_contacts().tobytes()


def _can_rest(scenario: Scenario) -> bool:
    cells = scenario.grid.cells
    return bool(cells.any() and cells[:, -1].any())


def search(scenario: Scenario, budget: int = 48, executor=None, workers: int | None = None,
           score: str = "objective", progress: Callable | None = None,
           should_stop: Callable[[], bool] | None = None, runner=None, batch_size: int | None = None,
           seed: int = 0, time_limit: float = 120.0, elite_fraction: float = 0.25,
           smoothing: float = 0.7, floor: float = 0.02, keep_results: int = 5) -> SearchResult:
    """Search the gait of ``scenario`` with at most ``budget`` solves (cross-entropy method).

    Runs on ``runner`` (a ``batch.Runner``), else on ``executor`` (a concurrent.futures
    executor: a ``batch.LocalPool`` or a Dask ``Client.get_executor()``), else on a
    local pool of ``workers`` processes made and closed here (a stop kills its running
    solves).  ``progress(solved, budget, best)`` is called after every solve, ``best``
    the best ``Ranked`` so far or None; ``should_stop()`` True ends the search early,
    with what is solved.  Display-free; call it from a background thread.
    """
    from .batch import Runner, Task

    if score not in SCORES:
        raise InputError(f"score: expected one of {', '.join(SCORES)}, got {score!r}")
    if not isinstance(budget, int) or budget < 1:
        raise InputError(f"budget: expected a whole number ≥ 1, got {budget!r}")
    t0 = time.perf_counter()
    n_cycles, presets, periods = gait_space(scenario)
    space = len(presets) ** n_cycles * len(periods)
    own = runner is None
    if own:
        runner = Runner(executor=executor, workers=workers)
    rng = np.random.default_rng(seed)
    P = np.full((n_cycles, len(presets)), 1.0 / len(presets))
    Q = np.full(len(periods), 1.0 / len(periods))
    seen: set = set()
    solved: list[Ranked] = []
    pending: dict[int, Ranked] = {}
    best: list = [None]
    rounds: list = []
    stopped = False
    next_index = [0]
    file_dicts: dict = {}  # id(Ranked) -> the scenario file's dict (with its presets)
    schedules: set = {_schedule(scenario)}  # contact schedules (K × 4) solved or queued

    def new_task(d: dict, item: Ranked) -> Task:
        i = next_index[0]
        next_index[0] += 1
        pending[i] = item
        return Task(i, d, time_limit, want_result=True, check=score == "fidelity")

    def on_row(task, r):
        item = pending.pop(task.index)
        item.summary = {k: v for k, v in r.items() if k != "result"}
        item.result = r.get("result")
        item.score = score_of(r, score)
        solved.append(item)
        if item.score is not None and (best[0] is None or item.score < best[0].score):
            best[0] = item
        # Keep the result files of the best few only.
        conv = sorted((s for s in solved if s.score is not None), key=lambda s: s.score)
        keep_ids = {id(s) for s in conv[:keep_results]} | {id(s) for s in solved if s.given}
        for s in solved:
            if id(s) not in keep_ids:
                s.result = None
        if progress is not None:
            progress(len(solved), budget, best[0])

    def stop():
        return bool(should_stop and should_stop())

    def key_of(pidx, gidx):
        return tuple(int(i) for i in pidx), int(gidx)

    def make(pidx, gidx) -> Ranked | None:
        names = tuple(presets[i] for i in pidx)
        d = gait_scenario_dict(scenario, names, periods[gidx])
        try:
            scn = scenario_from_dict(d)
        except InputError:
            return None
        if not _can_rest(scn):
            return None
        sig = _schedule(scn)
        if sig in schedules:  # the same contact schedule as one solved: the same problem
            return None
        schedules.add(sig)
        item = Ranked(scn, names, periods[gidx], None, {})
        file_dicts[id(item)] = d
        return item

    def log_prob(k):
        pidx, gidx = k
        return float(np.sum(np.log(P[np.arange(n_cycles), list(pidx)])) + np.log(Q[gidx]))

    def sample(n: int) -> list:
        out = []
        for _ in range(50 * n):
            if len(out) == n:
                break
            pidx = [rng.choice(len(presets), p=P[c]) for c in range(n_cycles)]
            gidx = rng.choice(len(periods), p=Q)
            k = key_of(pidx, gidx)
            if k in seen:
                continue
            seen.add(k)
            item = make(*k)
            if item is not None:
                out.append((k, item))
        if len(out) < n and space <= 200_000:  # concentrated: the most probable unsolved ones
            import itertools
            rest = [k for k in (key_of(p, g) for p in itertools.product(range(len(presets)), repeat=n_cycles)
                                for g in range(len(periods))) if k not in seen]
            rest.sort(key=log_prob, reverse=True)
            for k in rest:
                if len(out) == n:
                    break
                seen.add(k)
                item = make(*k)
                if item is not None:
                    out.append((k, item))
        return out

    try:
        # The scenario as given, first.
        given = Ranked(scenario, None, scenario.timing.gait_period, None, {}, given=True)
        own_presets = _presets_of(scenario)
        if own_presets and scenario.timing.gait_period in periods:
            seen.add(key_of([presets.index(p) for p in own_presets], periods.index(scenario.timing.gait_period)))
            given.presets = tuple(own_presets)
        _, stopped = runner.run([new_task(scenario.to_dict(), given)], on_row=on_row, should_stop=stop)
        slots = max(1, _slots(runner))
        batch = batch_size or max(6, 2 * slots)
        while not stopped and len(solved) < budget:
            items = sample(min(batch, budget - len(solved)))
            if not items:
                break  # the whole space is solved
            tasks = [new_task(file_dicts.pop(id(it)), it) for _, it in items]
            _, stopped = runner.run(tasks, on_row=on_row, should_stop=stop)
            rounds.append((len(solved), None if best[0] is None else best[0].score))
            conv = sorted((s for s in solved if s.score is not None and s.presets is not None),
                          key=lambda s: s.score)
            if not conv:
                continue
            elite = conv[:max(2, math.ceil(elite_fraction * len(conv)))]
            fp = np.zeros_like(P)
            fq = np.zeros_like(Q)
            for s in elite:
                for c, name in enumerate(s.presets):
                    fp[c, presets.index(name)] += 1.0
                fq[periods.index(s.gait_period)] += 1.0
            P = (1.0 - smoothing) * P + smoothing * fp / len(elite)
            Q = (1.0 - smoothing) * Q + smoothing * fq / len(elite)
            P = np.maximum(P, floor)
            P /= P.sum(axis=1, keepdims=True)
            Q = np.maximum(Q, floor)
            Q /= Q.sum()
    finally:
        if own:
            runner.close()
    ranked = sorted((s for s in solved if s.score is not None), key=lambda s: s.score)
    return SearchResult(ranked, given if given.summary else None, len(solved), space, stopped, score,
                        time.perf_counter() - t0, rounds)


def suggest(scenario: Scenario, n: int = 5, budget: int = 48, **kw) -> list[Ranked]:
    """The best ``n`` converged gaits for ``scenario`` (``search``'s ``ranked``, cut to
    ``n``), the scenario as given among them if it ranks; ``kw`` as for ``search``
    (``workers``, ``executor``, ``score``, ``progress``, ``should_stop`` …).  Each
    ``Ranked.scenario`` is the whole scenario with that gait (grid and timing), ready
    to apply; ``Ranked.result`` its result file's dict."""
    return search(scenario, budget=budget, keep_results=n, **kw).ranked[:n]


def _presets_of(scenario: Scenario) -> list[str]:
    """The preset of every cycle of the scenario's grid, or [] if a cycle is none of them."""
    n = scenario.timing.slots_per_cycle
    out = []
    for c in range(scenario.timing.n_cycles):
        block = scenario.grid.cells[:, c * n:(c + 1) * n]
        match = [p for p in PRESETS if np.array_equal(preset_cycle(p, n), block)]
        if not match:
            return []
        out.append(match[0])
    return out


def _slots(runner) -> int:
    from .batch import slots_of
    if runner.executor is None:
        runner.executor = runner.make_executor()
    return slots_of(runner.executor)


# --------------------------------------------------------------------------------------
# The command.


def add_arguments(p: argparse.ArgumentParser) -> None:
    from .sweep import add_executor_arguments

    p.add_argument("scenario", help="scenario file (quadruped-gui/scenario@1)")
    p.add_argument("--out", required=True, help="write the best scenario here (its result beside it)")
    p.add_argument("--budget", type=int, default=48, help="at most this many solves (default 48)")
    p.add_argument("--score", choices=SCORES, default="objective", help="what to minimise (default objective)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the search (default 0)")
    add_executor_arguments(p)


def result_path(out: Path) -> Path:
    """``BEST.json`` → ``BEST.result.json`` (beside it)."""
    stem = out.name[:-5] if out.name.endswith(".json") else out.name
    return out.with_name(stem + ".result.json")


def run(args) -> int:
    from ..files.scenario import load_scenario, write_json_atomic
    from .sweep import check_executor_arguments, ctrl_c_stops, progress_bar, runner_from_args

    check_executor_arguments(args)
    if args.budget < 1:
        raise InputError(f"--budget: must be ≥ 1, got {args.budget}")
    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"--out: no such directory {str(out.parent)!r}")
    n_cycles, presets, periods = gait_space(scenario)
    print(f"{scenario.name}: {len(presets)} move types per cycle × {n_cycles} cycles × "
          f"{len(periods)} gait periods ({', '.join(f'{g:g}' for g in periods)} s) = "
          f"{len(presets) ** n_cycles * len(periods)} gaits; budget {args.budget} solves, "
          f"score {args.score}", flush=True)
    with runner_from_args(args) as (runner, where), ctrl_c_stops() as stop:
        bar = progress_bar(args.budget, "search")

        def progress(done, budget, best):
            bar.n = done
            if best is not None:
                bar.set_postfix_str(f"best {best.score:.5g}", refresh=False)
            bar.refresh()

        try:
            res = search(scenario, args.budget, runner=runner, score=args.score, progress=progress,
                         should_stop=stop.is_set, seed=args.seed,
                         time_limit=args.timeout if args.timeout is not None else 120.0)
        except KeyboardInterrupt:  # the second Ctrl-C: quit at once
            from .batch import stop_executor
            if runner.executor is not None:
                stop_executor(runner.executor)
                runner.executor = None
            print("interrupted; nothing written", file=sys.stderr)
            return 1
        finally:
            bar.close()
    print(f"{'rank':>4}  {'score':>11}  {'objective':>11}  {'iter':>4}  {'solve s':>7}  gait")
    for i, r in enumerate(res.ranked[:5], 1):
        s = r.summary
        print(f"{i:>4}  {r.score:>11.6g}  {s['objective']:>11.6g}  {s['iterations']:>4}  "
              f"{s['solve_seconds']:>7.2f}  {r.label()}" + ("  (as given)" if r.given else ""))
    g = res.given
    if g is not None:
        rank = next((i for i, r in enumerate(res.ranked, 1) if r is g), None)
        given_txt = (f"as given: score {g.score:.6g}, rank {rank} of {len(res.ranked)}" if g.score is not None
                     else f"as given: {g.summary['status']}")
    else:
        given_txt = "as given: not solved"
    head = "stopped" if res.stopped else "done"
    print(f"{head}: {res.evaluated} solves of {res.space} gaits in {res.seconds:.1f} s on {where}; {given_txt}")
    best = res.best
    if best is None:
        print("no gait converged; nothing written")
        return 1
    d = best.scenario.to_dict()
    if best.presets is not None:
        d.pop("gait", None)
        d["presets"] = list(best.presets)
    d["name"] = f"{scenario.name}_best"
    write_json_atomic(out, d)
    rpath = result_path(out)
    if best.result is not None:
        best.result["name"] = d["name"]
        best.result["scenario"] = d
        write_json_atomic(rpath, best.result)
    print(f"best: {best.label()}, score {best.score:.6g}; wrote {out} and {rpath}")
    return 1 if res.stopped else 0
