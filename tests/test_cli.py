import json
import subprocess
import sys

import pytest

from builders import EXAMPLES, ROOT
from quadruped_gui.cli import main


def run_cli(*args):
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", *args], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def solved_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("res") / "run.result.json"
    code, stdout, stderr = run_cli("solve", str(EXAMPLES / "run.json"), "--out", str(out))
    return code, stdout, stderr, out


@pytest.mark.slow
def test_solve_example_shows_progress_and_summary(solved_run):
    code, stdout, stderr, out = solved_run
    assert code == 0, stderr
    lines = stdout.strip().splitlines()
    assert any("iter" in line and "primal inf" in line for line in lines)
    assert lines[-1].startswith("run: optimal") and "wrote" in lines[-1]
    assert "Traceback" not in stderr
    d = json.loads(out.read_text())
    assert d["format"] == "quadruped-gui/result@1" and d["status"] == "optimal"
    assert d["quaternion_step"] == "exp"
    K = len(d["t"])
    assert K == 21 and len(d["x"]) == K and len(d["x"][0]) == 25 and len(d["u"]) == K - 1
    assert len(d["contact"]) == K and len(d["model"]["foot_lower"]) == 4
    for key in ("name", "ipopt_status", "message", "iterations", "solve_seconds", "scenario", "initial",
                "final", "dt", "violations"):
        assert key in d


@pytest.mark.slow
def test_check_passes_on_a_solved_example_and_fails_on_a_tampered_one(solved_run, tmp_path):
    out = solved_run[3]
    code, stdout, _ = run_cli("check", str(out))
    assert code == 0, stdout
    assert "PASS" in stdout and "fidelity vs RK4" in stdout
    d = json.loads(out.read_text())
    d["x"][5][0] += 0.01  # move the body at knot 5: breaks the dynamics
    d["u"][3][2] = -50.0  # a pulling contact force (LF, if in contact) or a force in swing
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    code, stdout, _ = run_cli("check", str(bad))
    assert code == 1
    assert "FAIL" in stdout and "dynamics" in stdout.split("FAIL")[1] and "forces" in stdout.split("FAIL")[1]


@pytest.mark.slow
def test_solve_with_the_accurate_transcription_records_it_and_check_verifies_it(tmp_path):
    out = tmp_path / "jump.result.json"
    code, stdout, stderr = run_cli("solve", str(EXAMPLES / "jump.json"), "--transcription", "accurate",
                                   "--quiet", "--out", str(out))
    assert code == 0, stderr
    assert "transcription accurate" in stdout
    d = json.loads(out.read_text())
    assert d["transcription"] == "accurate" and len(d["mid"]) == len(d["t"]) - 1
    code, stdout, _ = run_cli("check", str(out))
    assert code == 0, stdout
    assert "against the accurate transcription" in stdout and "body-rate defect" in stdout


def test_bad_input_exits_2_with_a_message(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "quadruped-gui/scenario@1", "timing": {"total_time": 2}}')
    assert main(["solve", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "timing.cycle_period: missing" in err and "Traceback" not in err
    assert main(["solve", str(tmp_path / "nope.json")]) == 2
    assert "no such scenario file" in capsys.readouterr().err
    assert main(["check", str(bad)]) == 2
    assert "format" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["solve", str(bad), "--hessian", "bfgs"])
    assert e.value.code == 2


@pytest.mark.slow
def test_not_converged_exits_1(tmp_path):
    code, stdout, stderr = run_cli("solve", str(EXAMPLES / "jump.json"), "--max-iter", "3")
    assert code == 1
    assert "max_iter" in stdout and "Not converged after 3 iterations" in stderr


@pytest.mark.slow
def test_solver_settings_in_the_file_are_defaults_that_flags_override(tmp_path):
    d = json.loads((EXAMPLES / "jump.json").read_text())
    d["solver"] = {"max_iter": 2}
    p = tmp_path / "jump2.json"
    p.write_text(json.dumps(d))
    code, stdout, stderr = run_cli("solve", str(p), "--quiet")
    assert code == 1 and "Not converged after 2 iterations" in stderr
    code, stdout, stderr = run_cli("solve", str(p), "--quiet", "--max-iter", "500")
    assert code == 0 and "optimal" in stdout


def test_the_window_takes_the_same_arguments_with_or_without_the_gui_command(monkeypatch):
    pytest.importorskip("tkinter")
    import quadruped_gui.app as shell

    seen = []
    monkeypatch.setattr(shell, "run", lambda args: seen.append((args.scenario, args.worker)) or 0)
    assert main(["gui", "--worker", "thread"]) == 0
    assert main(["--worker", "thread", "x.json"]) == 0
    assert main(["x.json"]) == 0
    assert main([]) == 0
    assert seen == [(None, "thread"), ("x.json", "thread"), ("x.json", "process"), (None, "process")]
    with pytest.raises(SystemExit) as e:
        main(["gui", "--worker", "fibre"])
    assert e.value.code == 2


def test_max_iter_flag_follows_the_settings_rule(tmp_path, capsys):
    assert main(["solve", str(EXAMPLES / "jump.json"), "--max-iter", "-1"]) == 2
    assert "--max-iter: expected a whole number from 0 to 100000" in capsys.readouterr().err


def test_the_first_solve_after_installing_says_it_compiles_the_kernels(tmp_path, monkeypatch, capsys):
    # the kernels' compiled module is missing (a fresh install): solve says so before the
    # half a minute of compiling, and not when the module is there
    from quadruped_gui.nlp import kernels, kernels_aot
    loads = []
    monkeypatch.setattr(kernels, "_mode", None)
    monkeypatch.setattr(kernels, "activate", lambda: loads.append(1))
    monkeypatch.setattr(kernels_aot, "failed", lambda: False)
    for built, said in ((False, True), (True, False)):
        monkeypatch.setattr(kernels_aot, "built", lambda built=built: built)
        assert main(["solve", str(EXAMPLES / "run.json"), "--quiet", "--max-iter", "1"]) in (0, 1)
        err = capsys.readouterr().err
        assert ("compiling the solver's kernels once" in err) is said, err
    assert len(loads) >= 2  # (the command, before its solve; the problem too)
