"""What the warm-start mapping keeps of the previous plan (display-free): the net force
at each time, shared over the legs now down, and the feet the plan had planted."""
import json

import numpy as np
import pytest

from plans import solved_result
from quadruped_gui.files.scenario import scenario_from_dict
from quadruped_gui.nlp import warmstart
from quadruped_gui.schedule.contacts import runs
from quadruped_gui.trajopt import QuadrupedNLP

#: another gait on the same four slots (LF LH RF RH rows): legs down change in every
#: slot, the third slot is a flight, and RH comes down in the middle of its old swing
OTHER_GAIT = ["CCSS", "SSSC", "CSSC", "SCSS"]


def problem(gait=None, dt=None):
    d = solved_result()["scenario"]
    if gait is not None:
        d["gait"] = gait
    if dt is not None:
        d["timing"]["dt"] = dt
    return QuadrupedNLP(scenario_from_dict(json.loads(json.dumps(d))))


def net(u):
    return u.reshape(len(u), 4, 3).sum(axis=1)


@pytest.mark.parametrize("through", ["prepare", "map_plan"])
def test_where_the_legs_down_change_the_net_force_is_kept_and_shared(through):
    prev = solved_result()
    u_old, c_old = np.array(prev["u"]), np.array(prev["contact"], bool)
    nlp = problem(OTHER_GAIT)
    c = nlp.contact[:-1]
    assert (c != c_old[:-1]).any(axis=1).sum() >= 10 and (~c.any(axis=1)).any()
    if through == "prepare":
        u = warmstart.prepare(prev, nlp).u
    else:
        _, u = warmstart.map_plan(prev["t"], prev["x"], u_old, nlp.scenario.timing.times, nlp.contact,
                                  nlp.model.weight, contact_old=c_old)
    f = u.reshape(-1, 4, 3)
    down = c.any(axis=1)
    # the old plan's net force (about its weight, never a flight) wherever a leg is down now
    np.testing.assert_allclose(net(u)[down], net(u_old)[down], rtol=0.0, atol=1e-9)
    assert (net(u_old)[:, 2] > 0.5 * nlp.model.weight).all()
    # shared: every leg down where the legs changed pushes the same
    changed = (c != c_old[:-1]).any(axis=1) & down
    for k in np.nonzero(changed)[0]:
        np.testing.assert_allclose(f[k][c[k]], np.tile(net(u_old)[k] / c[k].sum(), (c[k].sum(), 1)), atol=1e-9)
    assert (f[~c] == 0.0).all()  # legs in the air, and the flight, push nothing


def test_onto_half_the_step_the_net_force_of_the_old_interval_is_kept():
    prev = solved_result()
    u_old = np.array(prev["u"])
    nlp = problem(dt=0.025)
    assert nlp.K == 2 * len(prev["t"]) - 1
    u = warmstart.prepare(prev, nlp).u
    # new interval k starts at 0.025 k s, inside old interval k // 2
    np.testing.assert_allclose(net(u), net(u_old)[np.arange(nlp.K - 1) // 2], rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("edit", ["half the step", "another gait"])
def test_a_planted_foot_stays_where_the_plan_had_it(edit):
    prev = solved_result()
    x_old, c_old = np.array(prev["x"]), np.array(prev["contact"], bool)
    feet_old = x_old[:, 13:].reshape(-1, 4, 3)
    nlp = problem(dt=0.025) if edit == "half the step" else problem(OTHER_GAIT)
    x = warmstart.prepare(prev, nlp).x
    feet = x[:, 13:].reshape(-1, 4, 3)
    ratio = (nlp.K - 1) // (len(x_old) - 1)
    checked = 0
    for i in range(4):
        for a, b in runs(c_old[:, i]):  # the old plan held the foot at feet_old[a]
            new = np.arange(ratio * a, ratio * b + 1)
            new = new[nlp.contact[new, i]]
            if edit == "another gait":  # only the new runs that lie inside the old one
                new = [k for k in new if all(ratio * a <= j <= ratio * b
                                             for r in runs(nlp.contact[:, i])
                                             if r[0] <= k <= r[1] for j in r)]
            for k in new:
                np.testing.assert_allclose(feet[k, i], feet_old[a, i], rtol=0.0, atol=1e-9)
                checked += 1
    assert checked >= 10
    # feet down on the new grid are on the ground, also where the plan had them in the air
    assert (feet[nlp.contact][:, 2] == 0.0).all()
    lifted = nlp.contact[:len(x_old)] & ~c_old if ratio == 1 else np.zeros(1, bool)
    assert edit == "half the step" or (feet_old[lifted][:, 2] > 0.01).any()


def test_an_unchanged_problem_maps_to_the_identity_idle_forces_included():
    prev = solved_result()
    nlp = problem()
    start = warmstart.prepare(prev, nlp)
    np.testing.assert_array_equal(start.x, prev["x"])
    np.testing.assert_array_equal(start.u, prev["u"])
    # a leg down that pushes nothing (on its bound f_z ≥ 0) keeps its zero too
    u_old = np.array(prev["u"])
    k = 3
    i = int(np.nonzero(nlp.contact[k])[0][0])
    u_old[k, 3 * i:3 * i + 3] = 0.0
    t = nlp.scenario.timing.times
    x, u = warmstart.map_plan(t, prev["x"], u_old, t, nlp.contact, nlp.model.weight, contact_old=nlp.contact)
    np.testing.assert_array_equal(u, u_old)
    np.testing.assert_array_equal(x, prev["x"])
