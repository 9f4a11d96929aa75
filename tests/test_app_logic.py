"""Display-free logic of the window: state, messages, parsing, replay, timing choices."""


import numpy as np
import pytest

from quadruped_gui.gui.logic import (SPEEDS, AppState, ReplayClock, SolveSession, Trajectory, cascade_timing, controls_for, outcome_text, parse_number)
from quadruped_gui.errors import InputError
from quadruped_gui.schedule.gait import whole_ratio
from quadruped_gui.srbd import euler_zyx_to_quat, quat_angle


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_controls_per_state():
    assert controls_for(AppState.IDLE, False) == (True, False, False, False)
    assert controls_for(AppState.SOLVING, True) == (False, True, True, True)
    c = controls_for(AppState.CANCELLING, False)
    assert not c.start and not c.cancel
    assert controls_for(AppState.DONE, True).start


def converged(**kw):
    return {"status": "optimal", "iterations": 12, "solve_seconds": 0.4, "message": "", **kw}


def test_session_solve_then_done():
    clock = FakeClock()
    s = SolveSession(clock)
    s.start()
    assert s.state is AppState.SOLVING
    assert "setting up" in s.progress_text()
    clock.now += 2.5
    assert s.handle(("iter", 3, 1.5e-2, 2e-1)) is None
    assert s.iteration == 3 and "iteration 3" in s.progress_text() and "2.5 s" in s.progress_text()
    assert s.history == [(3, 1.5e-2, 2e-1, 2.5)]
    with pytest.raises(RuntimeError):
        s.start()
    assert s.handle(("done", converged())) == "accepted"
    assert s.state is AppState.DONE and s.result["status"] == "optimal"
    assert s.outcome.startswith("Converged")
    s.start()  # again from DONE
    assert s.state is AppState.SOLVING and s.outcome == ""


def test_session_failure_keeps_previous_result():
    s = SolveSession(FakeClock())
    s.start()
    s.handle(("done", converged()))
    first = s.result
    s.start()
    assert s.handle(("done", {"status": "max_iter", "iterations": 500, "message": "",
                              "violations": {"dynamics": 1e-3, "no_slip": 4e-2}})) == "rejected"
    assert s.result is first
    assert "Not converged after 500 iterations" in s.outcome and "no slip" in s.outcome
    assert "previous trajectory is kept" in s.outcome
    s.start()
    assert s.handle(("error", "model: mass: must be positive")) == "rejected"
    assert s.result is first and "mass" in s.outcome


def test_session_cancel():
    s = SolveSession(FakeClock())
    assert not s.cancel()  # nothing to cancel
    s.start()
    assert s.cancel() and s.state is AppState.CANCELLING
    assert not s.cancel()
    assert "cancelling" in s.progress_text()
    assert s.handle(("done", {"status": "cancelled", "iterations": 4, "message": ""})) == "rejected"
    assert s.state is AppState.DONE and s.outcome.startswith("Cancelled after 4 iterations")
    assert s.handle(("done", converged())) is None  # stale message of an ended solve


def test_unknown_message_is_an_error():
    s = SolveSession(FakeClock())
    s.start()
    with pytest.raises(ValueError):
        s.handle(("bogus",))


@pytest.mark.parametrize("status,words", [
    ("optimal", "Converged"), ("acceptable", "acceptable"), ("max_iter", "Not converged after 7"),
    ("infeasible", "No feasible motion"), ("cancelled", "Cancelled after 7"), ("failed", "failed"),
])
def test_status_texts(status, words):
    r = {"status": status, "iterations": 7, "violations": {"friction": 0.2, "dynamics": 0.01}}
    text = outcome_text(r)
    assert words in text
    if status in ("max_iter", "infeasible"):
        assert "friction" in text


def test_outcome_prefers_the_solvers_message():
    assert outcome_text({"status": "optimal", "message": "Converged: a feasible motion."}) == \
        "Converged: a feasible motion."
    assert outcome_text({"status": "optimal", "iterations": 3}).startswith("Converged")


def test_parse_number():
    assert parse_number("mass", " 12,5 ") == 12.5
    for text, words in (("", "enter a number"), ("abc", "not a number"), ("nan", "finite"),
                        ("inf", "finite")):
        with pytest.raises(InputError, match=words):
            parse_number("mass", text)
    with pytest.raises(InputError, match="positive"):
        parse_number("mass", "-1", positive=True)
    with pytest.raises(InputError, match="at most 100"):
        parse_number("X range", "101", lo=5, hi=100)
    with pytest.raises(InputError, match="at least 5"):
        parse_number("X range", "1", lo=5, hi=100)


def make_traj():
    """Three knots (0.5 s apart) that keep the Euler step rule: x 0 → 1 → 3 m at 2 then
    4 m/s, yaw 0 → 90° at π rad/s then still, LF's foot 0 → 1 → 2 m."""
    t = np.array([0.0, 0.5, 1.0])
    x = np.zeros((3, 25))
    x[:, 0] = [0.0, 1.0, 3.0]
    x[:, 3] = [2.0, 4.0, 0.0]
    x[:, 2] = 0.42
    x[:, 6:10] = [euler_zyx_to_quat([0, 0, 0]), euler_zyx_to_quat([90, 0, 0]),
                  euler_zyx_to_quat([90, 0, 0])]
    x[0, 12] = np.pi
    x[:, 13] = [0.0, 1.0, 2.0]
    contact = np.array([[1, 1, 1, 1], [0, 1, 1, 0], [1, 1, 1, 1]], bool)
    return Trajectory(t, x, contact)


def test_trajectory_sampling_follows_the_step_rule():
    tr = make_traj()
    assert tr.duration == 1.0
    pos, quat, feet, contact = tr.sample(0.25)
    assert pos[0] == pytest.approx(0.5) and feet[0, 0] == pytest.approx(0.5)
    assert quat_angle(quat, euler_zyx_to_quat([45, 0, 0])) == pytest.approx(0.0, abs=1e-9)
    assert tr.sample(0.75)[0][0] == pytest.approx(1.0 + 0.25 * 4.0)
    assert tr.sample(0.75)[2][0, 0] == pytest.approx(1.5)
    # Contacts are the knot's at a knot and the step's between knots: LF pushes through
    # the step after its last contact knot (its force acts over [t_0, t_1)) and is in
    # the air through the step before it touches down again.
    assert list(contact) == [True] * 4
    assert tr.sample(0.0)[3][0] and tr.sample(0.49)[3][0] and not tr.sample(0.5)[3][0]
    assert not tr.sample(0.6)[3][0] and not tr.sample(0.99)[3][0] and tr.sample(1.0)[3][0]
    assert list(tr.sample(0.75)[3]) == [False, True, True, False]
    assert tr.sample(5.0)[0][0] == pytest.approx(3.0) and tr.sample(5.0)[3].all()
    assert tr.sample(-1)[0][0] == 0.0
    assert tr.com_path().shape == (3, 3)


def test_trajectory_from_result_validates():
    with pytest.raises(InputError, match="missing"):
        Trajectory.from_result({"t": [0, 1]})
    with pytest.raises(InputError, match="expected"):
        Trajectory.from_result({"t": [0, 1], "x": [[0] * 25], "contact": [[True] * 4] * 2})


def test_replay_clock_uses_wall_time_and_speed():
    clock = FakeClock()
    rc = ReplayClock(3.0, SPEEDS["normal"], clock)
    assert rc.time() == 0.0 and not rc.playing
    rc.play(0.0)
    clock.now += 1.0
    assert rc.time() == pytest.approx(1.0)
    rc.set_speed(SPEEDS["very slow"])
    clock.now += 1.0
    assert rc.time() == pytest.approx(1.1)
    rc.pause()
    clock.now += 10
    assert rc.time() == pytest.approx(1.1)
    rc.set_speed(5.0)
    rc.play()
    clock.now += 0.2
    assert rc.time() == pytest.approx(2.1)
    clock.now += 10
    assert rc.time() == 3.0 and rc.finished
    rc.pause()
    rc.play()  # from the end: starts again
    assert rc.time() == 0.0
    rc.seek(2.0)
    assert rc.time() == pytest.approx(2.0)
    rc.seek(99)
    assert rc.time() == 3.0
    assert list(SPEEDS) == ["very slow", "slow", "normal", "fast", "very fast"]  # the menu's order
    assert sorted(SPEEDS.values()) == list(SPEEDS.values()) and SPEEDS["normal"] == 1.0  # 1× is real time


@pytest.mark.parametrize("req", [(20, 1, 0.5, 0.01), (3, 2, 0.25, 0.05), (0.5, 1, 0.3, 0.02),
                                 (15, 4, 3, 0.1), (10, 3, 0.2, 0.02)])
def test_cascade_timing_offers_only_values_that_divide(req):
    timing, offered = cascade_timing(*req)
    assert timing.total_time == req[0]
    for c in offered["cycle"]:
        assert whole_ratio(timing.total_time, c)
    for g in offered["gait"]:
        assert whole_ratio(timing.cycle_period, g)
    for d in offered["dt"]:
        assert whole_ratio(timing.gait_period, d)
    assert timing.cycle_period in offered["cycle"] and timing.dt in offered["dt"]
    if whole_ratio(req[0], req[1]):
        assert timing.cycle_period == req[1]  # kept when it still divides


def test_a_note_of_the_solver_shows_until_its_first_iteration():
    # the first solve after installing waits for the kernels to be compiled: the progress
    # line says so instead of "setting up the problem", until the first iteration
    clock = FakeClock()
    s = SolveSession(clock)
    s.start()
    assert s.handle(("note", "compiling the solver's kernels")) is None
    clock.now += 12.0
    assert s.progress_text() == "solving… compiling the solver's kernels · 12.0 s"
    s.handle(("iter", 0, 1.0, 2.0))
    assert "compiling" not in s.progress_text() and "iteration 0" in s.progress_text()
    s.handle(("done", converged()))
    s.start()  # the next solve starts without it
    assert "setting up the problem" in s.progress_text()
