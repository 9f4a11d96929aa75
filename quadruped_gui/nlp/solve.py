"""The solve: a scenario's NLP (``problem.QuadrupedNLP``) handed to IPOPT, from the default
initial guess, a raw point, or a previous plan mapped by ``warmstart``, and its result."""

from __future__ import annotations

import logging
import time
from typing import Callable

import numpy as np

from ..files.results import summary_message
from ..files.scenario import Scenario
from . import ipopt_c
from . import warmstart as _ws
from .accurate import mid_guess
from .diagnose import hints, locate_failure
from .joint_groups import RANGE_SPREAD, RangeWatch, range_rows
from .problem import (STATUS_OF_IPOPT, WARM_START_OPTIONS, QuadrupedNLP, SolveOptions, SolveResult,
                      check_linear_solver, ipopt_options, ipopt_problem, scaled)

log = logging.getLogger(__name__)

#: solves after the first, with joint limits, that add rows where a plan took a joint out of
#: its range (``joint_groups.range_rows``); the last of them has rows at every knot
RANGE_ROUNDS = 2


def _problem(nlp: QuadrupedNLP, options: SolveOptions):
    """IPOPT's problem of ``nlp`` with the options of ``options``, and the binding's name."""
    problem = ipopt_problem(nlp)
    binding = "ctypes" if isinstance(problem, ipopt_c.CProblem) else "cyipopt"
    if scaled(options):
        problem.set_problem_scaling(1.0, *nlp.scaling())
    opts = ipopt_options(options, nlp.K)
    opts.update(options.extra_ipopt)
    for k, v in opts.items():
        problem.add_option(k, v)
    return problem, binding


def solve(scenario: Scenario, options: SolveOptions = SolveOptions(), progress: Callable | None = None,
          should_stop: Callable[[], bool] | None = None, x0: np.ndarray | None = None,
          warm_start=None) -> SolveResult:
    """Solve a scenario.  ``progress(iteration, inf_pr, inf_du)`` is called every
    iteration; ``should_stop()`` returning True cancels (IPOPT User_Requested_Stop).

    ``warm_start``: a previous plan to start from, a ``SolveResult``, a result file's
    dict (as loaded, validated or not) or a ``warmstart.WarmStart``; it is mapped onto
    this scenario's knots (``warmstart.prepare``).  With its multipliers the solve uses
    IPOPT's warm start (``WARM_START_OPTIONS``); without, only the primal point.
    ``x0`` (n,) is a raw starting point (ignored when ``warm_start`` is given).
    """
    ipopt_c.check_library()  # loads IPOPT's library once per process (not part of a solve's time)
    check_linear_solver(options.linear_solver)
    t_start = time.perf_counter()
    rows, watch, done = None, None, 0
    for attempt in range(RANGE_ROUNDS + 1):
        # With joint limits, the joint ranges' rows are generated (joint_groups.range_rows):
        # a plan that takes a joint out of its range is solved again from itself with rows
        # there, and at the last round with rows at that joint at every knot.
        nlp = QuadrupedNLP(scenario, options, range_rows=rows)
        nlp.should_stop = should_stop
        if progress is not None:
            nlp.progress = (lambda off: lambda it, pr, du: progress(off + it, pr, du))(done)
        problem, binding = _problem(nlp, options)
        mult = {}
        if attempt:
            z0 = np.clip(z, nlp.lb, nlp.ub)
        elif warm_start is not None:
            start = _ws.prepare(warm_start, nlp)
            z0 = np.clip(start.z, nlp.lb, nlp.ub)
            if start.has_multipliers:
                for k, v in WARM_START_OPTIONS.items():
                    if k not in options.extra_ipopt:
                        problem.add_option(k, v)
                mult = {"lagrange": start.lam, "zl": start.z_l, "zu": start.z_u}
        else:
            if x0 is not None and nlp.lay.n_mid and len(x0) == nlp.lay.n_xu:  # a start without midpoints
                x0 = np.concatenate([x0, mid_guess(nlp.lay.split(np.asarray(x0, float))[0]).ravel()])
            z0 = nlp.initial_guess() if x0 is None else np.clip(x0, nlp.lb, nlp.ub)
        z, info = problem.solve(z0, **mult)
        done += nlp.iterations
        code = int(info["status"])
        if not options.joint_limits or STATUS_OF_IPOPT.get(code) not in ("optimal", "acceptable"):
            break
        watch = watch or RangeWatch(scenario.model, nlp.K)
        spread = RANGE_SPREAD if attempt + 1 < RANGE_ROUNDS else None
        rows_next = range_rows(watch, nlp.lay.split(z)[0], rows, nlp.K, spread)
        if rows_next is None or attempt == RANGE_ROUNDS:
            break
        log.info("solve %s: a joint out of its range, solving again with %d range rows", scenario.name,
                 len(rows_next))
        rows = rows_next
    nlp.iterations = done
    seconds = time.perf_counter() - t_start
    raw_msg = info["status_msg"]
    ipopt_msg = raw_msg.decode() if isinstance(raw_msg, bytes) else str(raw_msg)
    status = STATUS_OF_IPOPT.get(code, "failed")
    viol = nlp.violations(z)
    failure = None
    if status not in ("optimal", "acceptable"):
        failure = locate_failure(nlp, z)
        failure["hint"] = hints(nlp, failure)
    xs, us = nlp.lay.split(z)
    log.info("solve %s: %s (%d), %d iterations, %.2f s", scenario.name, status, code, nlp.iterations, seconds)
    return SolveResult(status=status, ipopt_status=code, ipopt_message=ipopt_msg,
                       message=summary_message(status, nlp.iterations, seconds, viol, ipopt_msg, failure),
                       iterations=nlp.iterations, solve_seconds=seconds, t=scenario.timing.times,
                       x=xs.copy(), u=us.copy(), contact=nlp.contact.copy(), violations=viol,
                       objective=float(info["obj_val"]), n_variables=nlp.n, n_constraints=nlp.m,
                       jac_nnz=nlp.jac.nnz, hess_nnz=nlp.hess.nnz, transcription=options.transcription,
                       mid=nlp.lay.split_mid(z).copy() if nlp.lay.n_mid else None, failure=failure,
                       multipliers=nlp.multipliers(info), ipopt_binding=binding,
                       ipopt_fallback=None if binding == "ctypes" else ipopt_c.fallback_reason())
