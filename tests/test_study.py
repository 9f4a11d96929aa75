"""Study files, the batch runner (local pool and Dask), the sweep command."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from builders import EXAMPLES, ROOT, make_scenario
from quadruped_gui.studies.batch import LocalPool, Runner, Task
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.files.scenario import scenario_from_dict
from quadruped_gui.studies.study import load_study, run_study, study_from_dict
from quadruped_gui.trajopt import SolveOptions, solve
from study_hooks import fake, hooked_solve


def base_dict(**kw):
    """The small test scenario (1 s, two cycles of 0.5 s, dt 0.05) given by presets."""
    d = make_scenario(**kw).to_dict() | {"presets": ["trot", "trot"]}
    d.pop("gait")
    return d


def small_study(vary, **extra):
    base = base_dict()
    return study_from_dict({"format": "quadruped-gui/study@1", "name": "s", "base": base, "vary": vary, **extra})


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------------------
# Study files.


def test_candidates_are_the_product_of_the_vary_lists_in_study_order():
    st = small_study({"presets": [["trot", "walk"], "pace"], "timing.gait_period": [0.1, 0.25, 0.5],
                      "model.mass": [20, 40], "final.position.0": [1.2, 1.4]})
    cands = st.candidates()
    assert len(st) == len(cands) == 2 * 3 * 2 * 2
    assert [c.index for c in cands] == list(range(24))
    # The last key varies fastest.
    assert [c.values["final.position.0"] for c in cands[:4]] == [1.2, 1.4, 1.2, 1.4]
    assert [c.values["model.mass"] for c in cands[:4]] == [20, 20, 40, 40]
    assert cands[0].values == {"presets": ["trot", "walk"], "timing.gait_period": 0.1, "model.mass": 20,
                               "final.position.0": 1.2}
    c = cands[-1]
    assert c.values == {"presets": "pace", "timing.gait_period": 0.5, "model.mass": 40, "final.position.0": 1.4}
    scn = scenario_from_dict(c.scenario)
    assert scn.model.mass == 40 and scn.final.position == (1.4, 1.0, 0.42)
    assert scn.timing.gait_period == 0.5 and c.scenario["presets"] == ["pace", "pace"]
    assert all(c.valid for c in cands)  # every combination of this study is a valid scenario


def test_invalid_combinations_are_rows_with_their_message():
    st = small_study({"timing.gait_period": [0.25, 0.3], "model.mass": [30, -1]})
    cands = st.candidates()
    assert [c.valid for c in cands] == [True, False, False, False]
    assert "timing.gait_period" in cands[2].error and "0.3" in cands[2].error
    assert cands[1].error.startswith("model.mass: must be positive")
    with Runner(workers=1, fn=fake) as runner:
        rows, stopped = run_study(st, runner)
    assert not stopped and [r["index"] for r in rows] == [0, 1, 2, 3]
    assert [r["status"] for r in rows] == ["optimal", "invalid", "invalid", "invalid"]
    assert rows[1]["message"] == cands[1].error
    assert rows[0]["message"] == "fake, check True"
    with Runner(workers=1, fn=fake) as runner:
        rows, _ = run_study(st, runner, check=False)
    assert rows[0]["message"] == "fake, check False"


def test_presets_and_gait_replace_each_other():
    st = study_from_dict({"format": "quadruped-gui/study@1", "base": base_dict(),
                          "vary": {"gait": [["CCCC", "CCSC", "CCCC", "CSCC"]], "timing.gait_period": [0.25, 0.5]}})
    a, b = st.candidates()
    assert "presets" not in a.scenario and a.valid
    assert scenario_from_dict(a.scenario).grid.to_strings() == ["CCCC", "CCSC", "CCCC", "CSCC"]
    assert not b.valid and "gait: row LF has 4 slots; the timing gives 2" in b.error
    c = small_study({"presets": ["walk"]}).candidates()[0]
    assert "gait" not in c.scenario and c.scenario["presets"] == ["walk", "walk"]


def test_study_solver_settings_apply_to_every_candidate_and_vary_overrides_them():
    st = small_study({"solver.max_iter": [7, 9]}, solver={"max_iter": 3, "hessian": "limited-memory"})
    assert [c.scenario["solver"] for c in st.candidates()] == [
        {"max_iter": 7, "hessian": "limited-memory"}, {"max_iter": 9, "hessian": "limited-memory"}]


@pytest.mark.parametrize("study, message", [
    ({"base": {}, "vary": {}}, "format: expected 'quadruped-gui/study@1'"),
    ({"format": "quadruped-gui/study@1", "vary": {"model.mass": [1]}}, "base: missing"),
    ({"format": "quadruped-gui/study@1", "base": "nope.json", "vary": {"model.mass": [1]}}, "no such scenario file"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"model.weight": [1]}},
     "vary.model.weight: not a key of the scenario format"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"final.position.3": [1]}},
     "vary.final.position.3: not a key"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"model.mass": []}},
     "vary.model.mass: expected a non-empty list"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": []}, "vary: expected an object"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"model.mass": [1]}, "solver": {"hessian": "x"}},
     "solver.hessian: expected one of"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"model.mass": [1]}, "timeout": 0},
     "timeout: expected a positive number"),
    ({"format": "quadruped-gui/study@1", "base": "walk.json", "vary": {"model.mass": [1]}, "varry": 1},
     "varry: unknown key (did you mean vary?)"),
    ({"format": "quadruped-gui/study@1", "base": {"format": "quadruped-gui/scenario@1"}, "vary": {"model.mass": [1]}},
     "base.timing: missing"),
])
def test_malformed_study_files_name_the_key_and_exit_2(tmp_path, capsys, study, message):
    (tmp_path / "walk.json").write_text((EXAMPLES / "walk.json").read_text())
    p = tmp_path / "study.json"
    p.write_text(json.dumps(study))
    with pytest.raises(InputError, match=None) as e:
        load_study(p)
    assert message in str(e.value) and str(p) in str(e.value)
    assert main(["sweep", str(p), "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "r.csv").exists()


def test_sweep_arguments_are_checked(tmp_path, capsys):
    st = ROOT / "examples" / "studies" / "trot_run_gaits.json"
    assert main(["sweep", str(st), "--out", str(tmp_path / "r.csv"), "--workers", "0"]) == 2
    assert "--workers: must be ≥ 1" in capsys.readouterr().err
    assert main(["sweep", str(st), "--out", str(tmp_path / "no" / "r.csv")]) == 2
    assert "--out: no such directory" in capsys.readouterr().err
    assert main(["sweep", str(st), "--out", str(tmp_path / "r.csv"), "--scheduler", "localhost"]) == 2
    assert "--scheduler: expected an address" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    assert main(["sweep", str(st), "--out", str(tmp_path / "r.csv"), "--keep-results", str(tmp_path / "file")]) == 2
    assert "--keep-results: cannot use" in capsys.readouterr().err


def test_the_example_study_is_valid():
    st = load_study(ROOT / "examples" / "studies" / "trot_run_gaits.json")
    assert len(st) >= 12 and sum(c.valid for c in st.candidates()) >= 12


# --------------------------------------------------------------------------------------
# The runner: dying and hanging candidates.


def test_a_dying_candidate_a_killed_worker_and_a_hang_give_their_statuses_and_the_rest_completes():
    hooks = [None, "die", None, "hang", None, "kill_worker", None, "slow", None]
    tasks = [Task(i, {}, time_limit=0.5, payload={"hook": h}) for i, h in enumerate(hooks)]
    seen = []
    with Runner(workers=2, fn=fake) as runner:
        rows, stopped = runner.run(tasks, on_row=lambda t, r: seen.append(t.index))
    assert not stopped and sorted(rows) == list(range(len(hooks))) and sorted(seen) == sorted(rows)
    status = {i: r["status"] for i, r in rows.items()}
    assert status[1] == "failed" and "died (SIGKILL)" in rows[1]["message"]
    assert status[3] == "timeout" and "time limit 0.5 s" in rows[3]["message"]
    assert status[5] == "failed" and "worker process" in rows[5]["message"]
    for i in (0, 2, 4, 6, 7, 8):
        assert status[i] == "optimal" and rows[i]["objective"] == float(i)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as fh:
            return not any(line.startswith("State:") and "Z" in line.split()[1] for line in fh)
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_stop_keeps_finished_rows_and_kills_running_candidates(tmp_path):
    pid_files = [tmp_path / f"{i}.pid" for i in range(6)]
    tasks = [Task(i, {}, time_limit=1000, payload={"hook": "hang" if i >= 2 else None, "pid_file": str(pid_files[i])})
             for i in range(6)]
    rows_seen = []

    def stop():  # once both hanging candidates run
        return len(rows_seen) >= 2 and pid_files[2].exists() and pid_files[3].exists()

    with Runner(workers=2, fn=fake) as runner:
        rows, stopped = runner.run(tasks, should_stop=stop, on_row=lambda t, r: rows_seen.append(t.index))
        assert stopped and sorted(rows) == [0, 1]
        hung = [int(pid_files[i].read_text()) for i in (2, 3)]
        for _ in range(100):
            if not any(_alive(p) for p in hung):
                break
            time.sleep(0.05)
        assert not any(_alive(p) for p in hung)  # the running candidates were killed
        assert not pid_files[4].exists() and not pid_files[5].exists()  # the queued ones never started
        # A new pool serves the next run.
        rows2, stopped2 = runner.run([Task(9, {}, payload={})])
        assert not stopped2 and rows2[9]["status"] == "optimal"


@pytest.mark.slow
def test_a_row_equals_solving_that_candidate_alone(tmp_path):
    st = small_study({"presets": ["trot", "walk"], "final.position.0": [1.4]}, solver={"max_iter": 200})
    with Runner(workers=2) as runner:
        rows, _ = run_study(st, runner, keep_dir=tmp_path / "res")
    for cand, r in zip(st.candidates(), rows):
        alone = solve(scenario_from_dict(cand.scenario), SolveOptions(max_iter=200))
        assert r["status"] == alone.status
        assert r["iterations"] == alone.iterations
        assert math.isclose(r["objective"], alone.objective, rel_tol=1e-6)
        assert math.isclose(r["max_violation"], alone.max_violation, rel_tol=1e-3, abs_tol=1e-12)
        assert r["max_pos_defect_m"] > 0 and r["max_rot_defect_deg"] > 0
        saved = json.loads(open(r["result_file"]).read())
        assert (os.stat(r["result_file"]).st_mode & 0o777) == 0o666 & ~_umask()
        assert saved["status"] == alone.status and saved["scenario"]["name"] == cand.scenario["name"]


@pytest.mark.slow
def test_sweep_command_writes_rows_in_study_order_with_a_summary(tmp_path):
    study = {"format": "quadruped-gui/study@1", "name": "cli", "base": "base.json",
             "vary": {"timing.gait_period": [0.25, 0.3, 0.1], "presets": ["trot", "walk"]}}
    (tmp_path / "base.json").write_text(json.dumps(base_dict() | {"name": "b"}))
    (tmp_path / "study.json").write_text(json.dumps(study))
    out = tmp_path / "r.csv"
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "sweep", str(tmp_path / "study.json"),
                        "--out", str(out), "--workers", "2"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = read_csv(out)
    assert list(rows[0]) == ["index", "timing.gait_period", "presets", "status", "iterations", "objective",
                             "solve_seconds", "max_violation", "max_pos_defect_m", "max_rot_defect_deg",
                             "effort", "message"]
    assert [r["index"] for r in rows] == [str(i) for i in range(6)]
    assert [r["timing.gait_period"] for r in rows] == ["0.25", "0.25", "0.3", "0.3", "0.1", "0.1"]
    assert [r["presets"] for r in rows[:2]] == ['"trot"', '"walk"']
    assert [r["status"] for r in rows[2:4]] == ["invalid", "invalid"]
    assert rows[0]["status"] == "optimal" and float(rows[0]["objective"]) > 0
    assert all(r["status"] in ("optimal", "acceptable", "infeasible", "max_iter") and r["iterations"]
               for r in rows[:2] + rows[4:])
    counts = {s: sum(r["status"] == s for r in rows) for s in {r["status"] for r in rows}}
    last = p.stdout.strip().splitlines()[-1]
    assert last.startswith("6 candidates: ") and "lowest objective" in last
    assert all(f"{n} {s}" in last for s, n in counts.items())
    assert not (tmp_path / "r.csv.partial").exists()
    assert (os.stat(out).st_mode & 0o777) == 0o666 & ~_umask()


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


@pytest.mark.slow
def test_ctrl_c_stops_the_sweep_and_keeps_the_finished_rows(tmp_path):
    study = {"format": "quadruped-gui/study@1", "name": "int", "base": base_dict(),
             "vary": {"final.position.0": [1.1 + 0.02 * i for i in range(40)]}}
    (tmp_path / "study.json").write_text(json.dumps(study))
    out = tmp_path / "r.csv"
    proc = subprocess.Popen([sys.executable, "-m", "quadruped_gui", "sweep", str(tmp_path / "study.json"),
                             "--out", str(out), "--workers", "1"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    partial = tmp_path / "r.csv.partial"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if partial.exists() and len(partial.read_text().splitlines()) >= 3:  # header + 2 rows
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, stderr
    rows = read_csv(out)
    assert 2 <= len(rows) < 40
    idx = [int(r["index"]) for r in rows]
    assert idx == sorted(idx) and all(r["status"] == "optimal" for r in rows)
    assert "stopped" in stdout and "Traceback" not in stderr
    assert not partial.exists()


# --------------------------------------------------------------------------------------
# Dask.


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    yield cluster, client
    client.close()
    cluster.close()


@pytest.mark.slow
def test_dask_rows_equal_the_local_rows_and_failures_are_rows(dask_cluster):
    cluster, client = dask_cluster
    d = base_dict()
    tasks = [Task(0, d, time_limit=60), Task(1, d, time_limit=0.5, payload={"hook": "hang"}),
             Task(2, d | {"presets": ["walk", "trot"]}, time_limit=60), Task(3, d, payload={"hook": "die"}),
             Task(4, d | {"presets": ["all S", "all S"]}, time_limit=60)]
    with Runner(fn=hooked_solve, make_executor=lambda: client.get_executor(pure=False)) as runner:
        rows, stopped = runner.run(tasks)
    with Runner(workers=2, fn=hooked_solve) as runner:
        local, _ = runner.run(tasks)
    assert not stopped
    assert [rows[i]["status"] for i in range(5)] == ["optimal", "timeout", "optimal", "failed", "invalid"]
    assert "no foot is ever in contact" in rows[4]["message"]
    for i in (0, 2):
        assert rows[i]["status"] == local[i]["status"]
        assert math.isclose(rows[i]["objective"], local[i]["objective"], rel_tol=1e-6)


@pytest.mark.slow
def test_sweep_command_on_a_dask_scheduler(dask_cluster, tmp_path, capsys):
    cluster, _ = dask_cluster
    study = {"format": "quadruped-gui/study@1", "name": "dask", "base": base_dict(),
             "vary": {"presets": ["trot", "pace"], "model.mass": [25, 35]}}
    (tmp_path / "study.json").write_text(json.dumps(study))
    out = tmp_path / "r.csv"
    assert main(["sweep", str(tmp_path / "study.json"), "--out", str(out),
                 "--scheduler", cluster.scheduler_address]) == 0
    stdout = capsys.readouterr().out
    assert f"on the Dask cluster at {cluster.scheduler_address}" in stdout
    rows = read_csv(out)
    assert [r["index"] for r in rows] == ["0", "1", "2", "3"]
    assert [r["model.mass"] for r in rows] == ["25", "35", "25", "35"]
    assert all(r["status"] == "optimal" for r in rows)


def test_unreachable_scheduler_is_bad_input(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("quadruped_gui.studies.batch.CONNECT_TIMEOUT", 1.0)
    st = ROOT / "examples" / "studies" / "trot_run_gaits.json"
    assert main(["sweep", str(st), "--out", str(tmp_path / "r.csv"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "--scheduler: cannot connect to 'tcp://127.0.0.1:9'" in err and "Traceback" not in err


# --------------------------------------------------------------------------------------
# Terrain in studies (issue 20).


def kerb_study(vary, **extra):
    base = json.loads((EXAMPLES / "kerb.json").read_text())
    return study_from_dict({"format": "quadruped-gui/study@1", "name": "kerb", "base": base, "vary": vary, **extra})


def test_a_study_varies_a_terrain_features_number():
    st = kerb_study({"terrain.features[0].height": [0.04, 0.08], "terrain.features[0].center.0": [3.0, 3.2],
                     "terrain.edge_smoothing": [0.02, 0.05]})
    cands = st.candidates()
    assert len(cands) == 8 and all(c.valid for c in cands)
    last = scenario_from_dict(cands[-1].scenario).terrain
    assert last.features[0].height == 0.08 and last.features[0].center == (3.2, 1.0) and last.edge_smoothing == 0.05
    first = scenario_from_dict(cands[0].scenario).terrain
    assert first.features[0].height == 0.04 and first.features[0].size == (2.0, 3.0)
    assert st.base["terrain"]["features"][0]["height"] == 0.08  # the base is left as it was
    with Runner(workers=1, fn=fake) as runner:
        rows, _ = run_study(st, runner)
    assert [r["values"]["terrain.features[0].height"] for r in rows[:2]] == [0.04, 0.04]


@pytest.mark.parametrize("vary, message", [
    ({"terrain.features[1].height": [0.1]}, "vary.terrain.features[1].height: the base scenario's terrain has 1 feature"),
    ({"terrain.features[0].heigth": [0.1]}, "'heigth' is not a field of a terrain feature (did you mean height?)"),
    ({"terrain.features[0].rise": [0.1]}, "terrain.features[0] is a box and has no rise (its fields: center, size"),
    ({"terrain.features[0].height.0": [0.1]}, "vary.terrain.features[0].height.0: height has no element 0"),
    ({"terrain.features[0].kind": ["ramp"]}, "'kind' is not a field of a terrain feature"),
])
def test_a_terrain_key_the_base_does_not_have_is_refused_naming_it(vary, message):
    with pytest.raises(InputError) as e:
        kerb_study(vary)
    assert message in str(e.value)


def test_a_terrain_study_on_a_flat_base_is_refused():
    with pytest.raises(InputError, match="the base scenario has no terrain features"):
        small_study({"terrain.features[0].height": [0.1]})


def test_an_invalid_terrain_value_is_an_invalid_row_naming_the_key():
    cands = kerb_study({"terrain.features[0].size.1": [3.0, -1.0]}).candidates()
    assert cands[0].valid and not cands[1].valid
    assert "terrain.features[0].size" in cands[1].error


@pytest.mark.slow
def test_a_kerb_height_sweep_solves_each_height_over_its_own_kerb(tmp_path):
    st = kerb_study({"terrain.features[0].height": [0.04, 0.1]})
    with Runner(workers=2) as runner:
        rows, _ = run_study(st, runner, keep_dir=tmp_path / "res")
    assert [r["status"] for r in rows] == ["optimal", "optimal"], [r["message"] for r in rows]
    for r, h in zip(rows, (0.04, 0.1)):
        saved = json.loads(open(r["result_file"]).read())
        assert saved["scenario"]["terrain"]["features"][0]["height"] == h
        assert "PASS" in r["message"] or r["max_pos_defect_m"] > 0
