import json

import numpy as np
import pytest

from builders import make_scenario
from quadruped_gui.verify.check import check_result
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import result_to_dict, validate_result
from quadruped_gui.files.scenario import model_from_dict, model_to_dict
from quadruped_gui.srbd import FEET, Model
from quadruped_gui.schedule.swing import swing_arc, swing_mid_knots, swing_runs
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve


def test_swing_runs_skip_the_fixed_end_knots():
    c = np.array([[1, 0], [1, 0], [0, 0], [0, 1], [1, 1], [0, 1], [1, 0]], bool)
    assert swing_runs(c) == [(0, 2, 3), (0, 5, 5), (1, 1, 2)]  # leg 1's last swing is the fixed goal knot
    assert swing_mid_knots(c) == [(2, 0), (5, 0), (1, 1)]


def test_swing_height_is_a_model_field_in_the_file():
    assert Model().swing_height == 0.0
    assert "swing_height" not in model_to_dict(Model())
    m = model_from_dict({"swing_height": 0.08})
    assert m.swing_height == 0.08 and model_to_dict(m)["swing_height"] == 0.08
    with pytest.raises(InputError, match="swing height: must be ≥ 0"):
        Model(swing_height=-0.01)
    with pytest.raises(InputError, match="model.swing_height"):
        model_from_dict({"swing_height": "high"})


def test_swing_height_bounds_the_middle_knot_of_every_swing():
    scn = make_scenario(model={"swing_height": 0.07})
    nlp = QuadrupedNLP(scn)
    K = nlp.K
    zl = nlp.lb[:nlp.lay.n_x].reshape(K, 25)[:, FEET].reshape(K, 4, 3)[:, :, 2]
    mids = swing_mid_knots(nlp.contact)
    assert mids
    expected = np.zeros((K, 4))
    for k, i in mids:
        expected[k, i] = 0.07
    np.testing.assert_array_equal(zl, expected)
    z0 = nlp.initial_guess()
    assert np.all(z0 >= nlp.lb) and np.all(z0 <= nlp.ub)
    # without it, as before: every foot only above the ground
    zl0 = QuadrupedNLP(make_scenario()).lb[:nlp.lay.n_x].reshape(K, 25)[:, FEET].reshape(K, 4, 3)[:, :, 2]
    assert (zl0 == 0.0).all()


def _fake_plan():
    t = np.arange(7) * 0.1
    x = np.zeros((7, 25))
    foot = np.array([[0, 0, 0], [0, 0, 0], [0.1, 0, 0.05], [0.3, 0, 0.08], [0.4, 0, 0.0], [0.4, 0, 0], [0.4, 0, 0]])
    x[:, FEET] = np.tile(foot, (1, 4))
    return {"t": t.tolist(), "x": x.tolist()}, foot


def test_swing_arc_goes_through_the_knots_smoothly_and_never_below_ground():
    plan, foot = _fake_plan()
    for k in range(7):
        np.testing.assert_allclose(swing_arc(plan, 0.1 * k)[0], foot[k], atol=1e-12)
    ts = np.linspace(0.0, 0.6, 601)
    arc = swing_arc(plan, ts)
    assert arc.shape == (601, 4, 3)
    assert arc[:, :, 2].min() >= 0.0 and arc[:, 0, 2].max() <= 0.08 + 1e-12  # no dip, no overshoot
    np.testing.assert_allclose(arc[ts <= 0.1, 0], 0.0, atol=1e-12)  # planted: still
    np.testing.assert_allclose(arc[ts >= 0.4, 0] - foot[4], 0.0, atol=1e-12)
    v = np.diff(arc[:, 0], axis=0) / np.diff(ts)[:, None]
    assert np.abs(np.diff(v, axis=0)).max() < 0.2  # no kinks: the speed changes smoothly
    assert swing_arc(plan, -1.0).shape == (4, 3) and np.allclose(swing_arc(plan, 9.0)[0], foot[-1])


@pytest.mark.slow
def test_a_solve_with_swing_height_lifts_every_swing_and_passes_check():
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05, presets=["trot", "trot"],
                        goal=(1.3, 1.0, 0.42), model={"swing_height": 0.08})
    r = solve(scn)
    assert r.converged, r.message
    feet_z = r.x[:, FEET].reshape(-1, 4, 3)[:, :, 2]
    for i, a, b in swing_runs(r.contact):
        assert feet_z[a:b + 1, i].max() >= 0.08 - 1e-6
    d = validate_result(json.loads(json.dumps(result_to_dict(scn, r))))
    rep = check_result(d)
    assert rep.passed and "swing height" in rep.violations, rep.lines()
    d["x"] = np.array(d["x"]).tolist()
    a = d["arrays"]["x"]
    for i, s0, s1 in swing_runs(r.contact):
        a[s0:s1 + 1, 13 + 3 * i + 2] = 0.0  # pin the swings back to the ground
    assert "swing height" in check_result(d).violated
    arc = swing_arc(r, np.linspace(0, 1.0, 201))
    assert arc[:, :, 2].min() >= -1e-9
