"""The shared contact-run and planted-foot rules (quadruped_gui.schedule.contacts)."""

import numpy as np

from quadruped_gui.nlp.problem import QuadrupedNLP, SolveOptions
from quadruped_gui.nlp.warmstart import map_plan
from quadruped_gui.schedule.contacts import contact_runs, hold_planted, planted_knot, runs, swing_spans
from quadruped_gui.srbd import FEET

from builders import make_scenario


def test_runs_of_a_hand_written_pattern():
    assert runs([1, 1, 0, 1, 0, 0, 1]) == [(0, 1), (3, 3), (6, 6)]
    assert runs([0, 0, 0]) == []
    assert runs([1, 1, 1]) == [(0, 2)]
    assert runs([]) == []


def test_contact_runs_and_swing_spans_by_leg_then_time():
    contact = np.array([[1, 0], [1, 1], [0, 1], [1, 1]], bool)
    assert contact_runs(contact) == [(0, 0, 1), (0, 3, 3), (1, 1, 3)]
    assert swing_spans(contact) == [(0, 2, 2), (1, 0, 0)]


def test_planted_knot_is_the_start_the_goal_or_the_middle():
    assert planted_knot(0, 5, 20) == 0
    assert planted_knot(12, 19, 20) == 19
    assert planted_knot(0, 19, 20) == 0  # a foot down throughout stays at the start stance
    assert planted_knot(4, 9, 20) == 6
    assert planted_knot(4, 4, 20) == 4


def test_hold_planted_copies_the_planted_knot_through_each_run():
    K = 7
    feet = np.arange(K * 2 * 3, dtype=float).reshape(K, 2, 3)
    contact = np.zeros((K, 2), bool)
    contact[0:2, 0] = contact[3:6, 0] = True  # leg 0: a run from the start, one in the middle
    contact[5:7, 1] = True                    # leg 1: a run to the goal
    before = feet.copy()
    hold_planted(feet, contact)
    np.testing.assert_array_equal(feet[0:2, 0], before[[0, 0], 0])
    np.testing.assert_array_equal(feet[3:6, 0], before[[4, 4, 4], 0])
    np.testing.assert_array_equal(feet[5:7, 1], before[[6, 6], 1])
    np.testing.assert_array_equal(feet[2, 0], before[2, 0])      # swing knots untouched
    np.testing.assert_array_equal(feet[:5, 1], before[:5, 1])


def test_the_initial_guess_and_the_warm_start_plant_the_same_feet():
    # both hold a foot in contact at its planted knot: mapping the initial guess onto its
    # own knots keeps its planted feet where they are
    nlp = QuadrupedNLP(make_scenario(), SolveOptions())
    xs, us = nlp.lay.split(nlp.initial_guess())
    feet = xs[:, FEET].reshape(nlp.K, -1, 3)
    for i, a, b in contact_runs(nlp.contact):
        np.testing.assert_array_equal(feet[a:b + 1, i], np.repeat(feet[[planted_knot(a, b, nlp.K)], i], b - a + 1, 0))
    t = nlp.scenario.timing.times
    shifted = xs.copy()
    shifted[:, FEET] += 0.01 * np.arange(nlp.K)[:, None]  # feet that drift: the mapping must plant them
    x, _ = map_plan(t, shifted, us, t, nlp.contact, nlp.model.weight)
    mapped = x[:, FEET].reshape(nlp.K, -1, 3)
    drift = shifted[:, FEET].reshape(nlp.K, -1, 3)
    for i, a, b in contact_runs(nlp.contact):
        k = planted_knot(a, b, nlp.K)
        np.testing.assert_allclose(mapped[a:b + 1, i, :2], np.repeat(drift[[k], i, :2], b - a + 1, 0))
        np.testing.assert_array_equal(mapped[a:b + 1, i, 2], 0.0)
