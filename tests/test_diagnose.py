import json

import numpy as np
import pytest

from builders import make_scenario
from quadruped_gui.nlp.diagnose import hints, locate_failure
from quadruped_gui.files.results import failure_words, result_to_dict, summary_message, validate_result
from quadruped_gui.srbd import FEET, LEGS
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve


def feasible_like(nlp):
    return np.clip(nlp.initial_guess(), nlp.lb, nlp.ub)


@pytest.mark.parametrize("transcription", ["euler", "accurate"])
def test_the_largest_violation_is_located_by_group_time_and_leg(transcription):
    nlp = QuadrupedNLP(make_scenario(), SolveOptions(transcription=transcription))
    z = feasible_like(nlp)
    xs, _ = nlp.lay.split(z)
    k, i = next((k, i) for k, i in np.argwhere(~nlp.contact) if 0 < k < nlp.K - 1)
    xs[k, FEET.start + 3 * i] += 5.0  # a swing foot 5 m ahead of its box (no force, so no torque)
    f = locate_failure(nlp, z)
    assert (f["group"], f["knot"], f["leg"], f["unit"]) == ("kinematics", k, LEGS[i], "m")
    assert f["t"] == pytest.approx(k * nlp.dt) and f["value"] > 4.0
    assert failure_words(f) == f"{f['value']:.2g} m (kinematics, leg {LEGS[i]}, at t = {k * nlp.dt:.2f} s)"


def test_a_dynamics_violation_names_its_step_and_unit():
    nlp = QuadrupedNLP(make_scenario())
    z = feasible_like(nlp)
    xs, _ = nlp.lay.split(z)
    xs[12, 10] += 30.0  # ω at knot 12 jumps by 30 rad/s
    f = locate_failure(nlp, z)
    assert f["group"] == "dynamics" and f["unit"] == "rad/s" and f["knot"] in (11, 12) and f["leg"] is None


def test_a_bound_violation_names_the_leg_of_a_force():
    nlp = QuadrupedNLP(make_scenario())
    z = feasible_like(nlp)
    _, us = nlp.lay.split(z)
    k, i = np.argwhere(~nlp.contact[:-1])[0]
    us[k, 3 * i + 2] = 1e6  # a huge force on a foot in the air
    f = locate_failure(nlp, z)
    assert (f["group"], f["knot"], f["leg"], f["unit"]) == ("bounds", k, LEGS[i], "N")


def test_flight_hint_when_the_violation_is_in_the_air():
    nlp = QuadrupedNLP(make_scenario(total_time=1.0, gait=["CSCC", "CSCC", "CSCC", "CSCC"], goal=(1.5, 1, 0.42)))
    air = np.nonzero(~nlp.contact[:-1].any(axis=1))[0]
    assert air.size
    text = hints(nlp, {"knot": int(air[0]), "group": "dynamics"})
    assert "flight of" in text and "m/s upwards" in text
    assert "flight" not in hints(nlp, {"knot": 0, "group": "dynamics"})


def test_hint_names_a_start_at_rest_on_the_hind_feet_alone():
    # a bound from rest: 0.5 s on the hind feet only, the CoM 0.34 m ahead of them
    bound = QuadrupedNLP(make_scenario(total_time=2.0, cycle_period=1.0, presets=["run", "run"], goal=(3, 1, 0.42)))
    text = hints(bound, {"knot": 0, "group": "dynamics"})
    assert "starts at rest on LH/RH alone for 0.50 s with the CoM 0.34 m from the line of those feet" in text
    assert "'all C'" in text
    # the same bound between standing phases, and a trot (diagonal support through the CoM): no such hint
    for scn in (make_scenario(total_time=3.0, cycle_period=1.0, presets=["all C", "run", "all C"], goal=(3, 1, 0.42)),
                make_scenario(total_time=1.0, presets=["trot", "trot"])):
        assert "at rest on" not in hints(QuadrupedNLP(scn), {"knot": 0, "group": "dynamics"})


def test_summary_names_the_place_and_the_hint():
    f = {"group": "dynamics", "t": 1.2, "knot": 24, "leg": None, "value": 0.28, "unit": "m/s",
         "hint": "the goal is far"}
    msg = summary_message("max_iter", 500, 3.0, {"dynamics": 0.28}, failure=f)
    assert "largest violation 0.28 m/s (dynamics, at t = 1.20 s). Hint: the goal is far." in msg
    assert "most violated 0.28 m/s (dynamics, at t = 1.20 s)" in summary_message("infeasible", 9, 1.0, {}, failure=f)
    # without a location (older result files) the sentence is as before
    assert "largest violation: dynamics 0.28" in summary_message("max_iter", 5, 1.0, {"dynamics": 0.28})


def test_a_goal_too_far_for_the_time_ends_naming_group_time_and_the_distance_hint():
    scn = make_scenario(total_time=2.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot"] * 4,
                        goal=(13.0, 1.0, 0.42))
    r = solve(scn, SolveOptions(max_iter=15))
    assert r.status == "max_iter" and not r.converged
    f = r.failure
    assert f["group"] in r.violations and f["value"] == pytest.approx(max(r.violations.values()))
    assert 0.0 <= f["t"] <= 2.0
    assert f"({f['group'].replace('_', ' ')}" in r.message and f"at t = {f['t']:.2f} s" in r.message
    assert "goal is 12.0 m away" in r.message and "per cycle" in r.message
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r))))
    assert d["failure"]["group"] == f["group"] and d["failure"]["t"] == f["t"]
