"""The timeline's torque strip (outputs/timeline.py): per leg the largest |τ| / limit over its joints
in stance, against time, with a line at 1; only for a model with legs."""
import json

import numpy as np
import pytest

from plans import solved_robot_result, stepped_plan
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import validate_result
from quadruped_gui.outputs.timeline import DEFAULT_STRIPS, Timeline
from quadruped_gui.scene.scene3d import LEG_COLOURS
from quadruped_gui.srbd import LEGS
from quadruped_gui.verify.robot_limits import robot_limits


@pytest.fixture(scope="module")
def robot_plan():
    return validate_result(solved_robot_result())


def test_values_at_a_knot_are_the_checks_torque_use(robot_plan):
    tl = Timeline(robot_plan, strips=("torque",), fidelity=False)
    lim = robot_limits(robot_plan)
    limits = np.array([[lim.legs[leg].torque[j] for j in range(3)] for leg in LEGS])
    contact = robot_plan["arrays"]["contact"]
    for k in (0, 7, 14):
        v = tl.values_at(float(robot_plan["arrays"]["t"][k]))
        for i, leg in enumerate(LEGS):
            use = np.abs(lim.tau[k, i]) / limits[i]
            if contact[k, i]:
                assert v["torque_use"][leg] == pytest.approx(use.max(), rel=1e-9)
                assert v["torque_joint"][leg] == ("haa", "hfe", "kfe")[int(np.argmax(use))]
            else:
                assert v["torque_use"][leg] is None
    assert "τ/limit" in tl.readout(0.7)


def test_the_strip_draws_a_line_per_leg_and_the_motor_limit(robot_plan, tmp_path):
    tl = Timeline(robot_plan, strips=("contact", "torque"), fidelity=False)
    ax = tl.axes["torque"]
    lines = [ln for ln in ax.get_lines() if ln.get_label() in LEGS]
    assert [ln.get_label() for ln in lines] == list(LEGS)
    assert [ln.get_color() for ln in lines] == [LEG_COLOURS[leg] for leg in LEGS]
    limit = [ln for ln in ax.get_lines() if list(ln.get_ydata()) == [1.0, 1.0]]
    assert limit, "the line at 1 (the motor limit)"
    top = np.nanmax(tl.data.torque_use)
    assert 0.2 < top < 1.0 and ax.get_ylim()[1] >= 1.15
    for i, ln in enumerate(lines):  # in swing (no force) the leg's line has a gap
        y = np.asarray(ln.get_ydata(), float)
        assert np.isnan(y).any() and np.nanmax(y) == pytest.approx(np.nanmax(tl.data.torque_use[:, i]))
    tl.set_cursor(0.5)
    tl.save(tmp_path / "torque.png")
    assert (tmp_path / "torque.png").stat().st_size > 1000


def test_a_model_without_legs_leaves_the_strip_out():
    plan = stepped_plan()
    tl = Timeline(plan, strips=DEFAULT_STRIPS, fidelity=False)
    assert "torque" not in tl.strips and "torque" not in tl.values_at(0.3)
    with pytest.raises(InputError, match="torque needs a robot with legs"):
        Timeline(plan, strips=("torque",), fidelity=False)


def test_cli_plot_draws_the_strip_and_refuses_it_for_the_seed(robot_plan, tmp_path, capsys):
    path = tmp_path / "go2.result.json"
    path.write_text(json.dumps(solved_robot_result()))
    assert main(["plot", str(path), "--out", str(tmp_path / "go2.png"), "--strips", "force,torque"]) == 0
    assert "(force, torque)" in capsys.readouterr().out
    seed = tmp_path / "seed.result.json"
    from plans import raw
    seed.write_text(json.dumps(raw(stepped_plan())))
    assert main(["plot", str(seed), "--out", str(tmp_path / "seed.png"), "--strips", "torque"]) == 2
    assert "--strips: torque needs a robot with legs" in capsys.readouterr().err
