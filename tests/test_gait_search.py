"""Gait search (cross-entropy method over batched solves)."""
import json
import math
import os

import pytest

from builders import make_scenario
from quadruped_gui.studies.batch import Runner, row
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.studies.gait_search import (gait_scenario_dict, gait_space, result_path, score_of, search, suggest)
from quadruped_gui.files.results import load_result
from quadruped_gui.files.scenario import load_scenario, save_scenario, scenario_from_dict
from quadruped_gui.trajopt import solve


def toy(task):
    """A known landscape instead of a solve: the best gait is walk, trot, walk at 0.25 s;
    every other choice costs more, and a pace anywhere does not converge."""
    d = task.scenario
    presets = d.get("presets")
    if presets is None:  # the scenario as given (gait rows)
        return row("optimal", "", iterations=1, objective=50.0, max_pos_defect_m=0.0, max_rot_defect_deg=0.0,
                   effort=1.0, solve_seconds=0.0, max_violation=0.0)
    if "pace" in presets:
        return row("infeasible", "", iterations=3)
    want = ("walk", "trot", "walk")
    cost = sum(3.0 * (p != w) for p, w in zip(presets, want)) + 10.0 * abs(d["timing"]["gait_period"] - 0.25)
    return row("optimal", f"check {task.check}", iterations=1, objective=1.0 + cost, max_pos_defect_m=0.01 * cost,
               max_rot_defect_deg=cost, effort=2.0 + cost, solve_seconds=0.0, max_violation=0.0)


def three_cycles():
    return make_scenario(total_time=1.5, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["jump"] * 3)


def test_gait_space_is_the_presets_per_cycle_and_the_valid_gait_periods():
    scn = three_cycles()
    n, presets, periods = gait_space(scn)
    assert n == 3 and len(presets) == 7 and "all S" in presets
    assert periods == [0.1, 0.25, 0.5]  # 0.125 is offered for a 0.5 s cycle, but dt 0.05 does not divide it
    d = gait_scenario_dict(scn, ["walk", "trot", "run"], 0.1)
    s = scenario_from_dict(d)
    assert s.timing.gait_period == 0.1 and s.grid.n_slots == 15 and "gait" not in d


def test_scores():
    r = row("optimal", objective=2.0, effort=0.3, max_pos_defect_m=0.02, max_rot_defect_deg=1.5)
    assert score_of(r, "objective") == 2.0 and score_of(r, "effort") == 0.3
    assert math.isclose(score_of(r, "fidelity"), 3.5)
    assert score_of(row("infeasible", objective=1.0)) is None
    with pytest.raises(InputError, match="score"):
        score_of(r, "speed")


def test_search_finds_the_known_best_gait_and_skips_gaits_that_cannot_rest():
    scn = three_cycles()
    calls = []
    with Runner(workers=2, fn=toy) as runner:
        res = search(scn, budget=60, runner=runner, progress=lambda n, b, best: calls.append((n, b, best)))
    assert res.space == 7 ** 3 * 3 and res.evaluated == 60 and not res.stopped
    best = res.best
    assert best.presets == ("walk", "trot", "walk") and best.gait_period == 0.25 and best.score == 1.0
    assert [r.score for r in res.ranked] == sorted(r.score for r in res.ranked)
    assert all("pace" not in r.presets for r in res.ranked if r.presets)
    assert res.given.given and res.given.score == 50.0  # the scenario as given, solved first
    assert [c[0] for c in calls] == list(range(1, 61)) and calls[-1][2] is best
    # every solved gait ends with a foot down: "all S" is never solved in the last cycle
    assert all(r.presets[-1] != "all S" for r in res.ranked if r.presets)
    # the elite pulls the sampling distribution: the later half is better than the first
    scores = [s for _, _, b in calls for s in [b.score if b else None]]
    assert scores[-1] <= scores[len(scores) // 2]


def test_search_stops_when_asked_and_keeps_what_is_solved():
    scn = three_cycles()
    seen = []
    with Runner(workers=2, fn=toy) as runner:
        res = search(scn, budget=100, runner=runner, progress=lambda n, b, best: seen.append(n),
                     should_stop=lambda: len(seen) >= 10)
    assert res.stopped and 10 <= res.evaluated < 100 and res.ranked


def test_suggest_gives_the_best_few_ready_to_apply():
    scn = three_cycles()
    with Runner(workers=2, fn=toy) as runner:
        best = suggest(scn, n=3, budget=30, runner=runner)
    assert len(best) == 3 and best[0].score <= best[1].score <= best[2].score
    for r in best:
        assert r.scenario.timing.gait_period == r.gait_period
        assert r.scenario.grid.to_strings() == scenario_from_dict(
            gait_scenario_dict(scn, r.presets, r.gait_period)).grid.to_strings()


def test_search_enumerates_a_small_space():
    scn = make_scenario(total_time=0.5, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["jump"])
    with Runner(workers=1, fn=toy) as runner:
        res = search(scn, budget=100, runner=runner)
    # 7 presets × 3 periods = 21, less those that end in a flight (all S; run and jump at 2 slots
    # per cycle: stance, flight) and those with the contact schedule of one already solved ("all C"
    # at every period = jump at 1 slot): 13 gaits, plus the given one (jump @ 0.25 s, which ends
    # in a flight: the toy does not mind); 3 of them pace, which the toy does not converge
    assert res.evaluated == 14 and len(res.ranked) == 11 and res.space == 21
    schedules = [r.scenario.grid.knot_contacts().tobytes() for r in res.ranked]
    assert len(set(schedules)) == len(schedules)


def test_search_scores_by_effort_and_fidelity():
    scn = three_cycles()
    with Runner(workers=2, fn=toy) as runner:
        eff = search(scn, budget=40, runner=runner, score="effort")
        fid = search(scn, budget=40, runner=runner, score="fidelity")
    assert eff.best.score == pytest.approx(eff.best.summary["effort"])
    assert fid.best.score == pytest.approx(100 * fid.best.summary["max_pos_defect_m"]
                                           + fid.best.summary["max_rot_defect_deg"])
    assert fid.given.score == 0.0 and fid.best.given  # the given gait is the most faithful here
    # only the fidelity score pays for the RK4 check of every candidate
    assert eff.ranked[1].summary["message"] == "check False" and fid.ranked[1].summary["message"] == "check True"


def test_search_runs_on_a_dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        with Runner(fn=toy, make_executor=lambda: client.get_executor(pure=False)) as runner:
            res = search(three_cycles(), budget=24, runner=runner)
    assert res.evaluated == 24 and res.best.score < res.given.score


def test_search_command_rejects_bad_arguments(tmp_path, capsys):
    p = tmp_path / "s.json"
    save_scenario(p, three_cycles())
    assert main(["search", str(p), "--out", str(tmp_path / "b.json"), "--budget", "0"]) == 2
    assert "--budget: must be ≥ 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["search", str(p), "--out", str(tmp_path / "b.json"), "--score", "speed"])
    assert e.value.code == 2


@pytest.mark.slow
def test_search_beats_a_poor_given_gait_with_real_solves(tmp_path, capsys):
    # 1 s, two cycles of 0.5 s, each a bound at 0.1 s slots: a poor way to move 0.3 m
    scn = make_scenario(presets=["run", "run"], gait_period=0.1)
    p = tmp_path / "bounds.json"
    save_scenario(p, scn)
    out = tmp_path / "best.json"
    assert main(["search", str(p), "--out", str(out), "--budget", "8", "--workers", "2"]) == 0
    stdout = capsys.readouterr().out
    lines = stdout.splitlines()
    top = [ln for ln in lines if ln.strip()[:1].isdigit() and "@" in ln]
    assert 1 <= len(top) <= 5 and "as given: score" in stdout
    best = load_scenario(out)
    res = load_result(result_path(out))
    assert res["status"] == "optimal"
    given = solve(scn)
    alone = solve(best)
    assert alone.status == "optimal" and math.isclose(alone.objective, res["objective"], rel_tol=1e-6)
    assert alone.objective < given.objective  # a better gait than two bounds
    assert json.loads(out.read_text())["presets"]  # saved as presets per cycle
    mask = os.umask(0)
    os.umask(mask)
    assert all((os.stat(f).st_mode & 0o777) == 0o666 & ~mask for f in (out, result_path(out)))


@pytest.mark.slow
def test_the_gait_search_runs_on_a_terrain_scenario_and_keeps_its_terrain():
    """A small search over the kerb example: every candidate solves over the kerb (its
    gait's scenario carries the terrain), the given trot converges, and so does the best."""
    from builders import EXAMPLES
    scn = load_scenario(EXAMPLES / "kerb.json")
    with Runner(workers=2) as runner:
        res = search(scn, budget=4, runner=runner)
    assert res.evaluated == 4
    assert res.given.score is not None  # the kerb's trot, over the kerb
    assert all(r.scenario.terrain == scn.terrain for r in res.ranked) and len(res.ranked) >= 2
    assert res.best.score is not None and res.best.scenario.terrain == scn.terrain
    d = gait_scenario_dict(scn, ("walk",) * 3, 0.25)
    assert d["terrain"] == json.loads((EXAMPLES / "kerb.json").read_text())["terrain"]
