"""Commands import what they use: each command run in a fresh interpreter, and what is
then in ``sys.modules``.  ``--help`` lists the commands without importing them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from builders import ROOT, make_scenario

DISPLAY = {"tkinter", "matplotlib", "PIL"}
HEAVY = {"numpy", "numba", "scipy", "cyipopt"} | DISPLAY


def run_fresh(*argv: str) -> tuple[int, set[str], str]:
    """Exit code, the modules loaded, and stderr of ``quadruped-gui ARGV…`` in a fresh
    interpreter."""
    code = ("import sys, json\nfrom quadruped_gui.cli import main\n"
            "try:\n    rc = main(sys.argv[1:])\nexcept SystemExit as e:\n    rc = e.code\n"
            "print('\\n' + json.dumps({'rc': rc, 'modules': sorted(sys.modules)}))\n")
    p = subprocess.run([sys.executable, "-c", code, *argv], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    return out["rc"], set(out["modules"]), p.stderr


def loaded(modules: set[str], names: set[str]) -> list[str]:
    return sorted(m for m in modules if m.split(".")[0] in names)


@pytest.mark.parametrize("argv", [["--help"], ["-h"], ["--version"]])
def test_help_imports_no_numpy_and_no_command(argv):
    rc, modules, _ = run_fresh(*argv)
    assert rc == 0
    assert not loaded(modules, HEAVY)
    assert {m for m in modules if m.startswith("quadruped_gui")} <= {
        "quadruped_gui", "quadruped_gui.cli", "quadruped_gui.errors"}


def test_a_commands_help_imports_that_command_only():
    rc, modules, _ = run_fresh("export", "--help")
    assert rc == 0 and "quadruped_gui.outputs.export" in modules
    assert not loaded(modules, DISPLAY)
    assert not {"quadruped_gui.outputs.timeline", "quadruped_gui.outputs.animate", "quadruped_gui.studies.sweep",
                "quadruped_gui.trajopt"} & modules
    rc, modules, _ = run_fresh("gui", "--help")
    assert rc == 0 and not loaded(modules, HEAVY)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A small scenario solved by the command line (a few iterations: a result to read)."""
    d = tmp_path_factory.mktemp("cli")
    scn = make_scenario().to_dict()
    (d / "s.json").write_text(json.dumps(scn))
    rc, modules, err = run_fresh("solve", str(d / "s.json"), "--max-iter", "3", "--quiet", "--out", str(d / "r.json"))
    assert rc in (0, 1), err
    assert (d / "r.json").exists()
    study = {"format": "quadruped-gui/study@1", "name": "one", "base": "s.json",
             "vary": {"timing.gait_period": [0.25]}, "solver": {"max_iter": 2}}
    (d / "study.json").write_text(json.dumps(study))
    return d, modules


def test_solve_loads_no_display_library(files):
    _, modules = files
    assert "quadruped_gui.trajopt" in modules  # it did solve
    assert not loaded(modules, DISPLAY), loaded(modules, DISPLAY)
    assert not {m for m in modules if m.startswith(("quadruped_gui.outputs", "quadruped_gui.gui"))}


@pytest.mark.parametrize("command", ["check", "export", "sweep"])
def test_check_export_and_sweep_load_no_display_library(files, command):
    d, _ = files
    argv = {"check": ["check", str(d / "r.json")],
            "export": ["export", str(d / "r.json"), "--csv", str(d / "r.csv")],
            "sweep": ["sweep", str(d / "study.json"), "--out", str(d / "rows.csv"), "--workers", "1"]}[command]
    rc, modules, err = run_fresh(*argv)
    assert rc in (0, 1), err  # ran (a 3-iteration plan may fail the check)
    assert (command != "export" or (d / "r.csv").exists()) and (command != "sweep" or (d / "rows.csv").exists())
    assert not loaded(modules, DISPLAY), loaded(modules, DISPLAY)
    if command == "check":
        assert not loaded(modules, {"numba", "scipy", "cyipopt"})
        assert not {m for m in modules if m.startswith(("quadruped_gui.nlp", "quadruped_gui.trajopt"))}
