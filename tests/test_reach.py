import numpy as np
import pytest

from builders import EXAMPLES, make_scenario
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.schedule.reach import feet_outside, height_range, reach_problems
from quadruped_gui.files.scenario import load_scenario, save_scenario
from quadruped_gui.srbd import Model, euler_zyx_to_quat
from quadruped_gui.trajopt import QuadrupedNLP, solve


@pytest.mark.parametrize("start, words", [
    ((1, 1, 1.5), "CoM height 1.5 m is out of the legs' reach: with leg height 0.336 m the feet reach the "
                  "ground only for CoM heights 0.29–0.55 m"),
    ((1, 1, 0.2), "CoM height 0.2 m is out of the legs' reach"),
    ((1, 1, 1e5), "CoM height 100000 m is out of the legs' reach"),
])
def test_start_height_out_of_reach_is_refused_naming_the_key(start, words):
    scn = make_scenario(start=start)
    problems = reach_problems(scn)
    assert [k for k, _ in problems] == ["initial.position"]
    assert words in problems[0][1] and problems[0][1].startswith("initial.position: ")
    with pytest.raises(InputError, match="initial.position: CoM height"):
        QuadrupedNLP(scn)


def test_tilt_beyond_reach_names_the_orientation_key():
    scn = make_scenario(goal_euler=(0.0, 40.0, 0.0))
    (key, msg), = reach_problems(scn)
    assert key == "final.euler_zyx_deg"
    assert "40° about y" in msg and "at no CoM height" in msg


@pytest.mark.parametrize("roll", [120.0, 170.0, -150.0])
def test_a_tilt_whose_heights_are_all_below_the_ground_names_the_orientation_key(roll):
    scn = make_scenario(goal_euler=(0.0, 0.0, roll))
    (key, msg), = reach_problems(scn)
    assert key == "final.euler_zyx_deg" and "at no CoM height" in msg and "–-" not in msg


def test_tilt_within_reach_gives_the_height_range_at_that_tilt():
    scn = make_scenario(goal=(1.3, 1.0, 0.42), goal_euler=(0.0, 20.0, 0.0))
    (key, msg), = reach_problems(scn)
    assert key == "final.position" and "at a tilt of 20° about y" in msg and "0.38–0.41 m" in msg
    assert reach_problems(make_scenario(goal=(1.3, 1.0, 0.40), goal_euler=(0.0, 20.0, 0.0))) == []


def test_long_legs_with_a_low_body_name_both_poses():
    scn = make_scenario(model={"feet": {"leg_height": 1.0}})
    keys = [k for k, _ in reach_problems(scn)]
    assert keys == ["initial.position", "final.position"]


@pytest.mark.parametrize("euler", [(0, 0, 0), (30, 10, -5), (0, 20, 0), (90, -15, 0), (0, 25, 10)])
def test_height_range_is_exactly_where_every_foot_is_in_its_box(euler):
    m = Model()
    q = euler_zyx_to_quat(euler)
    rng = height_range(m, q)
    heights = np.linspace(0.01, 1.0, 800)
    ok = [h for h in heights if not feet_outside(m, (0.0, 0.0, h), q)]
    if rng is None:
        assert ok == []
    else:
        assert min(ok) >= rng[0] - 1e-9 and max(ok) <= rng[1] + 1e-9
        assert min(ok) - rng[0] < 2e-3 and rng[1] - max(ok) < 2e-3


def test_examples_and_edge_poses_are_not_refused():
    for path in sorted(EXAMPLES.glob("*.json")):
        assert reach_problems(load_scenario(path)) == [], path.name
    lo, hi = height_range(Model(), np.array([1.0, 0, 0, 0]))
    assert reach_problems(make_scenario(start=(1, 1, lo), goal=(1.3, 1, hi))) == []
    assert reach_problems(make_scenario(goal_euler=(180.0, 8.0, -6.0), goal=(1.2, 1.0, 0.40))) == []
    small = {"mass": 12.0, "body_size": [0.6, 0.3, 0.1],
             "feet": {"lf_xy": [0.2, 0.1], "leg_height": 0.25, "lf_to_lh": 0.4, "lf_to_rf": 0.2}}
    assert reach_problems(make_scenario(start=(1, 1, 0.3), goal=(1.4, 1.2, 0.3), model=small)) == []


def test_cli_exits_2_with_the_reach_message(tmp_path, capsys):
    p = tmp_path / "high.json"
    save_scenario(p, make_scenario(start=(1, 1, 1.5)))
    assert main(["solve", str(p)]) == 2
    err = capsys.readouterr().err
    assert "initial.position: CoM height 1.5 m is out of the legs' reach" in err and "Traceback" not in err


@pytest.mark.slow
def test_a_motion_at_the_edge_of_reach_still_solves():
    lo, hi = height_range(Model(), np.array([1.0, 0, 0, 0]))
    scn = make_scenario(total_time=1.0, cycle_period=0.5, start=(1, 1, lo + 0.01), goal=(1.2, 1, hi - 0.01))
    r = solve(scn)
    assert r.converged, r.message
