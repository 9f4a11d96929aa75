"""The one sampler of a plan (scene/sampler.py): the replay's body and the overlays are
the same samples, and the samples are the knots at the knots' times."""

import numpy as np
import pytest

from plans import raw, stepped_plan
from quadruped_gui.files.results import validate_result
from quadruped_gui.gui.logic import Trajectory
from quadruped_gui.scene import sampler

TRANSCRIPTIONS = [None, "euler", "accurate"]


def plan_of(transcription, swing_height=0.0):
    d = raw(stepped_plan(transcription))
    d["model"] = dict(d["model"], swing_height=swing_height)
    return d


def times_of(d):
    t = np.asarray(d["t"])
    h = t[1] - t[0]
    between = np.concatenate([t[:-1] + f * h for f in (0.013, 0.25, 0.5, 0.731, 0.999)])
    return np.sort(np.concatenate([t, between, [t[-1] + 1.0, t[0] - 1.0]]))


@pytest.mark.parametrize("swing_height", [0.0, 0.05])
@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_the_replays_body_and_the_overlays_are_the_same_samples(transcription, swing_height):
    d = plan_of(transcription, swing_height)
    replay = Trajectory.from_result(d)  # what the window draws the body with
    v = validate_result(d)  # what the overlays, timeline, CSV and GIF sample
    for t in times_of(d):
        pos, quat, feet, contact = replay.sample(t)
        body = sampler.robot_pose_at(v, t)
        over = sampler.overlay_state_at(v, t)
        np.testing.assert_array_equal(pos, body.position)
        np.testing.assert_array_equal(pos, over.position)
        np.testing.assert_array_equal(quat, body.quat)
        np.testing.assert_array_equal(feet, over.feet)
        np.testing.assert_array_equal(feet, body.feet)
        assert tuple(bool(c) for c in contact) == over.contact == body.contact


@pytest.mark.parametrize("swing_height", [0.0, 0.05])
@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_the_samples_hit_the_knots_exactly(transcription, swing_height):
    d = plan_of(transcription, swing_height)
    a = validate_result(d)["arrays"]
    x, contact, tk = a["x"], a["contact"], a["t"]
    s = sampler.sample_plan(validate_result(d), tk)
    np.testing.assert_array_equal(s.p, x[:, 0:3])
    np.testing.assert_array_equal(s.v, x[:, 3:6])
    np.testing.assert_array_equal(s.q, x[:, 6:10])
    np.testing.assert_array_equal(s.w, x[:, 10:13])
    np.testing.assert_array_equal(s.feet.reshape(-1, 12), x[:, 13:25])
    np.testing.assert_array_equal(s.contact, contact)
    np.testing.assert_array_equal(s.knot, np.arange(len(tk)))
    replay = Trajectory.from_result(d)
    for k, t in enumerate(tk):
        pos, quat, feet, c = replay.sample(t)
        np.testing.assert_array_equal(np.concatenate([pos, quat, feet.ravel()]),
                                      np.concatenate([x[k, 0:3], x[k, 6:10], x[k, 13:25]]))
        np.testing.assert_array_equal(c, contact[k])


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_between_knots_the_replay_is_the_transcriptions_step_not_a_chord(transcription):
    """The accurate plan's translation is p_k + τ v_k + ½ τ² a_k, not the chord between
    knots (what the replay drew before); an Euler plan's is p_k + τ v_k, the chord."""
    d = plan_of(transcription)
    v = validate_result(d)
    x, u, tk = v["arrays"]["x"], v["arrays"]["u"], v["arrays"]["t"]
    k, tau = 6, 0.02
    h = tk[k + 1] - tk[k]
    pos = Trajectory.from_result(d).sample(tk[k] + tau)[0]
    acc = u[k].reshape(4, 3).sum(axis=0) / d["model"]["mass"] - np.array([0, 0, d["model"]["gravity"]])
    half = 0.5 * tau * tau * acc if transcription == "accurate" else 0.0
    np.testing.assert_allclose(pos, x[k, 0:3] + tau * x[k, 3:6] + half, rtol=0, atol=1e-12)
    chord = x[k, 0:3] + tau / h * (x[k + 1, 0:3] - x[k, 0:3])
    gap = np.abs(pos - chord).max()
    assert gap > 1e-4 if transcription == "accurate" else gap < 1e-12


def test_swing_arcs_lift_the_feet_between_knots_where_the_plan_has_a_swing_height():
    flat, arc = plan_of(None), plan_of(None, 0.05)
    t = np.asarray(flat["t"])
    times = t[:-1] + 0.3 * (t[1] - t[0])
    lin = sampler.sample_plan(validate_result(flat), times).feet
    cur = sampler.sample_plan(validate_result(arc), times).feet
    assert np.abs(cur - lin).max() > 1e-4  # the arc is not the chord
    contact = validate_result(flat)["arrays"]["contact"]
    still = contact[:-1] & contact[1:]  # planted through the step: no motion either way
    np.testing.assert_allclose(cur[still], lin[still], rtol=0, atol=1e-12)


def test_knots_without_forces_are_sampled_for_their_pose_by_the_euler_rule():
    d = plan_of(None)
    bare = {"t": d["t"], "x": d["x"], "contact": d["contact"]}  # not a full result
    full = validate_result(d)
    times = times_of(d)
    s = sampler.sample_plan(full, times)
    replay = Trajectory.from_result(bare)
    for i, t in enumerate(times):
        pos, quat, feet, contact = replay.sample(t)
        np.testing.assert_array_equal(pos, s.p[i])
        np.testing.assert_array_equal(quat, s.q[i])
        np.testing.assert_array_equal(feet, s.feet[i])
        np.testing.assert_array_equal(contact, s.contact[i])
    k = sampler.sample_knots(d["t"], d["x"], d["contact"], times)
    assert k.v is None and k.w is None and k.forces is None
