"""The terrain examples (examples/kerb.json, stairs.json, ramp.json, gap.json) solve optimal
from the command line and pass ``check`` (slow); a gap longer than the robot can stride or
stand across ends not optimal; ``export``, ``plot`` and ``animate`` run on a terrain result."""

import json
import subprocess
import sys

import numpy as np
import pytest

from builders import EXAMPLES, ROOT
from plans import solved_terrain_result

TERRAIN_EXAMPLES = ("kerb", "stairs", "ramp", "gap")


def run_cli(*args, timeout=600):
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", *args], capture_output=True, text=True,
                       cwd=ROOT, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def test_the_terrain_examples_carry_terrain_and_a_clearance():
    for name in TERRAIN_EXAMPLES:
        d = json.loads((EXAMPLES / f"{name}.json").read_text())
        assert d["terrain"]["features"], name
        assert d["model"]["swing_clearance"] > 0, name


@pytest.mark.slow
@pytest.mark.parametrize("name", TERRAIN_EXAMPLES)
def test_a_terrain_example_solves_optimal_and_passes_check(name, tmp_path):
    out = tmp_path / "r.json"
    code, stdout, stderr = run_cli("solve", str(EXAMPLES / f"{name}.json"), "--out", str(out))
    assert code == 0, stderr
    d = json.loads(out.read_text())
    assert d["status"] == "optimal"
    assert d["scenario"]["terrain"] == json.loads((EXAMPLES / f"{name}.json").read_text())["terrain"]
    code, stdout, stderr = run_cli("check", str(out))
    assert code == 0, stdout + stderr
    assert "PASS" in stdout and "terrain gap" in stdout and "swing clearance" in stdout


@pytest.mark.slow
def test_a_gap_longer_than_the_trot_can_stand_across_is_never_optimal(tmp_path):
    """The gap example's trot before a 2.2 m gap. (The default robot's leg boxes let a
    diagonal pair stand 1.7 m apart, so a 1.5 m gap can be straddled: that one solves.)"""
    d = json.loads((EXAMPLES / "gap.json").read_text())
    d["terrain"]["features"][0].update(start=[1.8, 1.0], length=2.2)
    d["final"]["position"] = [4.5, 1.0, 0.42]
    p = tmp_path / "long_gap.json"
    p.write_text(json.dumps(d))
    out = tmp_path / "r.json"
    code, stdout, stderr = run_cli("solve", str(p), "--out", str(out))
    assert code in (1, 2), stdout + stderr
    if code == 2:
        assert "gap" in stderr and "Traceback" not in stderr
    else:
        assert json.loads(out.read_text())["status"] != "optimal"
        assert "optimal (" not in stdout


@pytest.fixture(scope="module")
def terrain_result(tmp_path_factory):
    p = tmp_path_factory.mktemp("terrain") / "kerb.result.json"
    p.write_text(json.dumps(solved_terrain_result()))
    return p


@pytest.mark.parametrize("command, out", [("export", "--csv plan.csv"), ("plot", "--out plan.png"),
                                          ("animate", "--out plan.gif --fps 4 --size 240x180")])
def test_export_plot_and_animate_run_on_a_terrain_result(terrain_result, command, out, tmp_path):
    flag, name = out.split()[0], out.split()[1]
    args = [command, str(terrain_result), flag, str(tmp_path / name), *out.split()[2:]]
    code, stdout, stderr = run_cli(*args)
    assert code == 0, stderr
    assert (tmp_path / name).stat().st_size > 0
    assert "Traceback" not in stderr


def test_animate_draws_the_terrain_faces_under_the_robot(terrain_result):
    from quadruped_gui.outputs.animate import Replay
    from quadruped_gui.scene.scene3d import GROUND
    d = json.loads(terrain_result.read_text())
    pts, prims = Replay(d, size=(240, 180)).static
    faces = [p for p in prims if p.key[0] == "feature"]
    kinds = {p.key[2] for p in faces}
    assert kinds == {"top", "riser", "side-", "side+"} and all(p.layer == GROUND for p in faces)
    top = next(p for p in faces if p.key[2] == "top")
    np.testing.assert_allclose(pts[list(top.idx), 2], 0.08, atol=1e-6)  # the kerb's top at its height
    del d["scenario"]["terrain"]
    assert not [p for p in Replay(d, size=(240, 180)).static[1] if p.key[0] == "feature"]
