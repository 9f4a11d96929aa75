"""``check`` on a verified result broken slightly, one constraint at a time.

Each test takes a solved result that passes (``plans.solved_result``), breaks one
constraint by a little (a force 2 % outside its pyramid, a planted foot moved 1 mm, …)
and expects the verdict FAIL naming that constraint; only the rows the change feeds
(listed per case, usually the dynamics) may fail beside it.
"""

import math

import numpy as np
import pytest

from plans import solved_result
from quadruped_gui import srbd
from quadruped_gui.files.results import validate_result
from quadruped_gui.verify.check import check_result

TRANSCRIPTIONS = ("euler", "accurate")


class Plan:
    """A verified result's arrays, to break and check."""

    def __init__(self, transcription):
        self.d = solved_result(transcription)
        self.x = np.array(self.d["x"])
        self.u = np.array(self.d["u"])
        self.contact = np.array(self.d["contact"], bool)
        self.mid = np.array(self.d["mid"]) if "mid" in self.d else None
        self.model = self.d["model"]
        self.K = len(self.x)

    def report(self):
        d = dict(self.d, x=self.x.tolist(), u=self.u.tolist())
        if self.mid is not None:
            d["mid"] = self.mid.tolist()
        return check_result(validate_result(d))

    def foot(self, k, i):
        return self.x[k, 13 + 3 * i:16 + 3 * i]

    def force(self, k, i):
        return self.u[k, 3 * i:3 * i + 3]

    def pushing(self):
        """(k, i) of the contact force with the largest f_z."""
        fz = np.where(self.contact[:-1], self.u[:, 2::3], -np.inf)
        k, i = np.unravel_index(np.argmax(fz), fz.shape)
        return int(k), int(i)

    def planted(self):
        """(k, i): leg i down at knots k − 1, k and k + 1, k inside the horizon."""
        for k in range(1, self.K - 1):
            for i in range(4):
                if self.contact[k - 1:k + 2, i].all():
                    return k, i
        raise AssertionError("no planted foot")

    def swinging(self):
        """(k, i): leg i in the air at knots k − 1, k and k + 1."""
        for k in range(2, self.K - 2):
            for i in range(4):
                if not self.contact[k - 1:k + 2, i].any():
                    return k, i
        raise AssertionError("no swing")


def assert_fails_naming(rep, name, may_also=("dynamics",)):
    assert not rep.passed
    assert name in rep.violated, rep.lines()
    assert set(rep.violated) <= {name, *may_also}, rep.lines()
    assert name in rep.verdict()


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_the_verified_results_pass(transcription):
    rep = Plan(transcription).report()
    assert rep.passed, rep.lines()
    assert "swing height" in rep.violations  # (so that its tamper test means something)


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_force_two_percent_outside_its_pyramid_fails_friction(transcription):
    plan = Plan(transcription)
    k, i = plan.pushing()
    f = plan.force(k, i)
    f[1] = -1.02 * plan.model["friction"] * f[2]  # on the −y side
    assert_fails_naming(plan.report(), "friction")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_planted_foot_moved_a_millimetre_fails_no_slip(transcription):
    plan = Plan(transcription)
    k, i = plan.planted()
    plan.foot(k, i)[0] += 1e-3
    assert_fails_naming(plan.report(), "no slip")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_quaternion_off_unit_norm_fails_unit_quaternion(transcription):
    plan = Plan(transcription)
    plan.x[plan.K // 2, 6:10] *= 1.0 + 1e-4
    assert_fails_naming(plan.report(), "unit quaternion")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_foot_a_centimetre_outside_its_box_fails_kinematics(transcription):
    plan = Plan(transcription)
    k, i = plan.swinging()
    r = srbd.quat_to_rot(plan.x[k, 6:10] / np.linalg.norm(plan.x[k, 6:10]))
    rel = r.T @ (plan.foot(k, i) - plan.x[k, 0:3])
    rel[0] = plan.model["foot_upper"][i][0] + 0.01  # 1 cm ahead of the box
    plan.foot(k, i)[:] = plan.x[k, 0:3] + r @ rel
    # (a swinging foot pushes nothing, so nothing else changes)
    assert_fails_naming(plan.report(), "kinematics", may_also=())


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("what", ["position", "orientation", "velocity", "feet"])
def test_the_final_pose_off_fails_final_state(transcription, what):
    plan = Plan(transcription)
    x = plan.x[-1]
    if what == "position":
        x[1] += 1e-3
    elif what == "orientation":  # a further 0.001 rad about z
        x[6:10] = srbd.quat_mul(x[6:10], np.array([math.cos(5e-4), 0.0, 0.0, math.sin(5e-4)]))
    elif what == "velocity":
        x[3] += 1e-3
    else:
        x[13] += 1e-3  # (the LF foot is planted at the end: its no-slip row feeds too)
    assert_fails_naming(plan.report(), "final state", may_also=("dynamics", "no slip"))


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("what", ["position", "orientation", "rate"])
def test_the_start_state_off_fails_initial_state(transcription, what):
    plan = Plan(transcription)
    x = plan.x[0]
    if what == "position":
        x[2] += 1e-3
    elif what == "orientation":
        x[6:10] = srbd.quat_mul(x[6:10], np.array([math.cos(5e-4), math.sin(5e-4), 0.0, 0.0]))
    else:
        x[10] += 1e-3
    assert_fails_naming(plan.report(), "initial state")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_force_on_a_swinging_foot_fails_forces(transcription):
    plan = Plan(transcription)
    k, i = plan.swinging()
    plan.force(k, i)[2] = 1.0
    assert_fails_naming(plan.report(), "forces")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("what", ["pulling", "above the limit"])
def test_a_pulling_or_too_large_contact_force_fails_forces(transcription, what):
    plan = Plan(transcription)
    k, i = plan.pushing()
    f = plan.force(k, i)
    if what == "pulling":
        f[:] = (0.0, 0.0, -1.0)
    else:  # 1 % above the bound, inside the pyramid
        f[:] = (0.0, 0.0, 1.01 * plan.model["force_limit"])
    rep = plan.report()
    assert_fails_naming(rep, "forces", may_also=("dynamics", "friction") if what == "pulling" else ("dynamics",))
    assert what.split()[-1] in rep.where["forces"]


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("what", ["lifted", "below"])
def test_a_foot_off_the_ground_in_contact_or_below_it_fails_ground(transcription, what):
    plan = Plan(transcription)
    if what == "lifted":
        k, i = plan.planted()
        plan.foot(k, i)[2] = 1e-3
    else:
        k, i = plan.swinging()
        plan.foot(k, i)[2] = -1e-3
    assert_fails_naming(plan.report(), "ground")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("what", ["velocity", "rate", "position"])
def test_a_state_off_its_step_fails_dynamics(transcription, what):
    plan = Plan(transcription)
    k = plan.K // 2
    col = {"velocity": 4, "rate": 12, "position": 0}[what]
    plan.x[k, col] += 1e-4
    # (moving the body moves the feet in its frame: a box the plan touches feeds too)
    assert_fails_naming(plan.report(), "dynamics", may_also=("kinematics",) if what == "position" else ())


def test_an_accurate_midpoint_off_fails_dynamics():
    plan = Plan("accurate")
    plan.mid[plan.K // 2, 5] += 1e-4  # ω_m
    assert_fails_naming(plan.report(), "dynamics", may_also=())
    plan = Plan("accurate")
    plan.mid[plan.K // 2, 1] += 1e-4  # q_m
    assert_fails_naming(plan.report(), "dynamics", may_also=())


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_a_swing_short_of_its_height_fails_swing_height(transcription):
    plan = Plan(transcription)
    k, i = plan.swinging()
    a = k
    while not plan.contact[a - 1, i]:
        a -= 1
    b = k
    while not plan.contact[b + 1, i]:
        b += 1
    top = plan.model["swing_height"]
    plan.x[a:b + 1, 13 + 3 * i + 2] = np.minimum(plan.x[a:b + 1, 13 + 3 * i + 2], top - 1e-3)
    assert_fails_naming(plan.report(), "swing height", may_also=())
