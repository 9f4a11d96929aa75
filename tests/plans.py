"""Result dicts for the tests: plans built by stepping the dynamics forward (no solve:
the plan satisfies its own step rule exactly, so sampling, plots and overlays can be
tested fast), and a small verified solve (``solved_result``, once per process)."""
import json

import numpy as np

from builders import make_scenario
from quadruped_gui import srbd
from quadruped_gui.files.results import file_dict, result_to_dict, validate_result
from quadruped_gui.trajopt import SolveResult


def stepped_plan(transcription=None, status="optimal", w0=(0.2, -0.3, 0.5), objective=1.25):
    """A 1 s trot (dt 0.05, 21 knots) stepped from rest at (1, 1, 0.42) with nonzero body
    rate, pushing forces in contact and swing feet lifting and moving; a result dict,
    validated. ``transcription``: None (key absent: Euler), "euler" or "accurate"."""
    scn = make_scenario(total_time=1.0, cycle_period=0.5, gait_period=0.25, dt=0.05)
    model = scn.model
    timing = scn.timing
    contact = scn.grid.knot_contacts()
    K, dt = timing.n_knots, timing.dt
    x = np.zeros((K, srbd.NX))
    x[0, srbd.P] = scn.initial.position
    x[0, srbd.Q] = scn.initial.quat
    x[0, srbd.W] = w0
    x[0, srbd.FEET] = model.stance(scn.initial.position, scn.initial.quat).ravel()
    u = np.zeros((K - 1, srbd.NU))
    mid = np.zeros((K - 1, 7))  # accurate plans: the midpoints [q_m, ω_m] of each step
    for k in range(K - 1):
        n_c = max(1, int(contact[k].sum()))
        for i in range(4):
            if contact[k, i]:
                fz = model.weight / n_c * (1.0 + 0.3 * np.sin(k + i))
                u[k, 3 * i:3 * i + 3] = (0.2 * fz * np.cos(k), -0.1 * fz, fz)
        rate = srbd.dynamics(model, x[k], u[k])
        p, v, q, w = x[k, srbd.P], x[k, srbd.V], x[k, srbd.Q], x[k, srbd.W]
        a, wd = rate[srbd.V], rate[srbd.W]
        w1 = w + dt * wd
        if transcription == "accurate":  # the Hermite–Simpson rotation of nlp/accurate.py
            x[k + 1, srbd.P] = p + dt * v + 0.5 * dt * dt * a
            wm = 0.5 * (w + w1) + 0.01 * np.array([1.0, -2.0, 0.5])  # a midpoint rate off the chord
            psi1 = (w + 4 * wm + w1) / 6 + dt / 24 * np.cross(w, w1)
            psim = (5 * w + 8 * wm - w1) / 24
            mid[k] = np.concatenate([srbd.quat_mul(q, srbd.quat_exp(0.5 * dt * psim)), wm])
            x[k + 1, srbd.Q] = srbd.quat_mul(q, srbd.quat_exp(0.5 * dt * psi1))
        else:
            x[k + 1, srbd.P] = p + dt * v
            x[k + 1, srbd.Q] = srbd.quat_mul(q, srbd.quat_exp(0.5 * dt * w))
        x[k + 1, srbd.V] = v + dt * a
        x[k + 1, srbd.W] = w1
        feet = x[k, srbd.FEET].reshape(4, 3).copy()
        for i in range(4):
            if not contact[k + 1, i]:
                feet[i] += (0.03, 0.0, 0.0)
                feet[i, 2] = 0.04
            elif not contact[k, i]:
                feet[i, 2] = 0.0
        x[k + 1, srbd.FEET] = feet.ravel()
    res = SolveResult(status=status, ipopt_status=0 if status == "optimal" else -1,
                      ipopt_message="Optimal Solution Found." if status == "optimal" else "Maximum number of iterations exceeded.",
                      message="", iterations=17, solve_seconds=0.25, t=timing.times, x=x, u=u, contact=contact,
                      violations={"dynamics": 0.0}, objective=objective)
    d = json.loads(json.dumps(result_to_dict(scn, res)))
    if transcription is not None:
        d["transcription"] = transcription
    if transcription == "accurate":
        d["mid"] = mid.tolist()
    return validate_result(d)


def raw(d):
    """The JSON-able part of a validated result dict (for writing a file)."""
    return file_dict(d)


_SOLVED: dict = {}


def solved_result(transcription="euler"):
    """A verified result (status optimal, ``check`` passes): a 1 s trot (21 knots) turning
    20° on the way to (1.3, 1.1, 0.42), swing height 5 cm, solved once per test process
    (a fraction of a second) with ``transcription`` "euler" or "accurate".  A fresh
    JSON-able dict each call (callers may change it)."""
    if transcription not in _SOLVED:
        from quadruped_gui.trajopt import SolveOptions, solve
        scn = make_scenario(goal=(1.3, 1.1, 0.42), goal_euler=(20.0, 0.0, 0.0), model={"swing_height": 0.05},
                            name="verified")
        opts = SolveOptions(transcription=transcription)
        r = solve(scn, opts)
        assert r.status == "optimal", r.message
        _SOLVED[transcription] = json.dumps(result_to_dict(scn, r, opts))
    return json.loads(_SOLVED[transcription])


_SOLVED_TERRAIN: dict = {}


def solved_terrain_result():
    """A verified result on terrain: a 1.5 s trot from (1.5, 1, 0.42) up the 8 cm kerb
    (``terrains.KERB``, its edge at x = 2 m) to (2.1, 1, 0.50), swing clearance 3 cm;
    solved once per test process. A fresh JSON-able dict each call."""
    if not _SOLVED_TERRAIN:
        from terrains import KERB
        from quadruped_gui.trajopt import solve
        scn = make_scenario(total_time=1.5, start=(1.5, 1.0, 0.42), goal=(2.1, 1.0, 0.50),
                            model={"swing_clearance": 0.03}, terrain=KERB, name="kerb")
        r = solve(scn)
        assert r.status == "optimal", r.message
        _SOLVED_TERRAIN["kerb"] = json.dumps(result_to_dict(scn, r))
    return json.loads(_SOLVED_TERRAIN["kerb"])


_SOLVED_ROBOT: dict = {}


def solved_robot_result(robot="unitree_go2"):
    """A verified result of a robot with legs (``model.robot``): a 1 s trot of the Go2 from
    (0, 0) to (0.3, 0.05) at its stand height, solved once per test process.  A fresh
    JSON-able dict each call."""
    if robot not in _SOLVED_ROBOT:
        from quadruped_gui.model.robot import library_robot
        from quadruped_gui.trajopt import solve
        h = library_robot(robot).stand_height
        scn = make_scenario(start=(0.0, 0.0, h), goal=(0.3, 0.05, h), model={"robot": robot}, name=robot)
        r = solve(scn)
        assert r.status == "optimal", r.message
        _SOLVED_ROBOT[robot] = json.dumps(result_to_dict(scn, r))
    return json.loads(_SOLVED_ROBOT[robot])
