import json
import subprocess
import sys

import numpy as np
import pytest

from builders import EXAMPLES, ROOT
from plans import stepped_plan
from quadruped_gui.verify.check import check_result
from quadruped_gui.outputs.report import NOT_CONVERGED_MARK, solve_report
from quadruped_gui.files.results import file_dict, validate_result


def test_report_shows_checks_own_lines_and_numbers():
    d = stepped_plan()
    rep = solve_report(d)
    chk = check_result(d)
    lines = rep.lines()
    n = len(chk.lines())
    assert lines[-n - 2:-2] == chk.lines()
    assert lines[-1] == chk.verdict()
    kp = int(np.argmax(chk.pos_defect))
    assert lines[-2].startswith("worst steps") and f"position at t {0.05 * kp:.3f}–{0.05 * (kp + 1):.3f} s" in lines[-2]
    assert rep.violations == chk.violations
    assert rep.worst_position == (int(np.argmax(chk.pos_defect)), float(chk.pos_defect.max()))
    assert rep.worst_rotation == (int(np.argmax(chk.rot_defect_deg)), float(chk.rot_defect_deg.max()))


def test_converged_report_header():
    rep = solve_report(stepped_plan(objective=1.25))
    assert rep.converged
    head = rep.header_lines()
    assert not any(NOT_CONVERGED_MARK in h for h in head)
    assert "iterations 17" in head[-1] and "objective 1.25" in head[-1] and "solver time 0.25 s" in head[-1]
    assert "transcription euler" in head[-1]
    assert not any(h.startswith("IPOPT") for h in head)


def test_not_converged_report_is_marked_with_ipopts_message():
    rep = solve_report(stepped_plan(status="max_iter"))
    assert not rep.converged
    head = rep.header_lines()
    assert head[0].startswith(NOT_CONVERGED_MARK) and "max_iter" in head[0]
    assert any(h.startswith("IPOPT -1: Maximum number of iterations exceeded") for h in head)


def test_missing_objective_and_time_are_said_so():
    d = stepped_plan()
    raw = {k: v for k, v in file_dict(d).items() if k not in ("objective", "solve_seconds")}
    rep = solve_report(validate_result(raw))
    assert rep.objective is None and "objective not recorded" in rep.text()
    assert "solver time not recorded" in rep.text()


@pytest.mark.slow
def test_report_of_a_real_solve_has_the_numbers_check_prints(tmp_path):
    res = tmp_path / "walk.result.json"
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(EXAMPLES / "walk.json"), "--out",
                        str(res), "--max-iter", "8", "--quiet"], capture_output=True, text=True, cwd=ROOT,
                       timeout=300)
    assert p.returncode == 1  # stopped early: not converged, violations to show
    chk = subprocess.run([sys.executable, "-m", "quadruped_gui", "check", str(res)], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    d = validate_result(json.loads(res.read_text()))
    rep = solve_report(d)
    printed = chk.stdout.strip().splitlines()[1:]  # after check's header line
    mine = [line for line in rep.lines() if not line.startswith("worst steps")]
    assert mine[-len(printed):] == printed
    assert rep.header_lines()[0].startswith(NOT_CONVERGED_MARK)
    assert isinstance(d["objective"], float) and f"{d['objective']:.6g}" in rep.text()
