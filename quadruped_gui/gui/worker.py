"""Solving off the Tk thread: a worker thread or a child process, speaking one protocol.

Messages (plain tuples, put on a queue, drained by the window's ``after()`` loop)::

    ("iter", k, inf_pr, inf_du)   one IPOPT iteration (from its intermediate callback)
    ("note", text)                 what the solver does before its first iteration (the
                                   first time after installing: it compiles its kernels)
    ("done", result_dict)          the solve ended; the "quadruped-gui/result@1" dict
                                   (its "warm_start" key says whether it started warm)
    ("error", message)             it could not run (bad input, solver crash)

``ProcessSolver`` (the default) runs ``trajopt.solve`` in a child process started
with the ``spawn`` method: cyipopt calls IPOPT while holding Python's GIL, so a thread
would stall the Tk loop for the length of each factorisation (``benchmarks/bench_gui.py``
measures both). The child is started once and kept for the next solves, so only the
first START pays for importing the solver; Cancel sets a shared ``Event`` that the
solve's ``should_stop`` reads at every iteration. An IPOPT iteration of a long horizon
can take seconds (one sparse factorisation after another), so when the child has not
answered a cancel within ``cancel_grace`` seconds it is terminated, a "cancelled"
result is reported, and a fresh child is started for the next solve. ``close()``
stops the child and, if it does not end within its timeout, terminates it.

This module never imports tkinter.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import queue
import threading
import time
from typing import Callable

from .. import trajopt
from ..errors import InputError
from ..files.results import result_to_dict
from ..files.scenario import scenario_from_dict
from .processes import exit_with_parent

log = logging.getLogger(__name__)

SolveFunction = Callable  # solve(scenario, options=, progress=, should_stop=) like trajopt.solve


def run_job(scenario_dict: dict, settings: dict | None, emit: Callable[[tuple], None],
            should_stop: Callable[[], bool], solve: SolveFunction | None = None,
            warm_start: dict | None = None) -> None:
    """Solve one scenario, emitting the protocol's messages; never raises.

    ``settings`` are the user's solver settings (``solver_settings``); ``solve`` has
    ``trajopt.solve``'s signature (default: that one). A module-level function
    pickles by reference, so it reaches a ``spawn`` child as it is. A function that
    returns a dict has it sent as the result as it is (for tests).

    ``warm_start``: a previous result dict (``quadruped-gui/result@1``, with its
    ``multipliers`` when it has them) to start from, mapped onto the new knots by
    ``solve``; when it cannot be mapped (the solve raises before any iteration), the
    scenario is solved cold. The result's ``"warm_start"`` key says which it was.
    """
    solve = solve or trajopt.solve
    try:
        scenario = scenario_from_dict(scenario_dict)
        options = trajopt.solve_options(settings)
        iterations = [0]

        def progress(k, inf_pr, inf_du):
            iterations[0] += 1
            emit(("iter", int(k), float(inf_pr), float(inf_du)))

        from ..nlp import kernels
        if kernels.needs_compiling():
            emit(("note", "compiling the solver's kernels (once after installing, about 30 s)"))
        warm = warm_start is not None
        if warm:
            try:
                result = solve(scenario, options=options, progress=progress, should_stop=should_stop,
                               warm_start=warm_start)
            except (InputError, ValueError, KeyError, TypeError) as e:
                if iterations[0]:
                    raise
                log.info("warm start not usable (%s); solving cold", e)
                warm = False
        if not warm:
            result = solve(scenario, options=options, progress=progress, should_stop=should_stop)
        if not isinstance(result, dict):
            result = result_to_dict(scenario, result, options)
        result["warm_start"] = warm
        emit(("done", result))
    except InputError as e:
        emit(("error", str(e)))
    except Exception as e:  # reported to the user, logged with its traceback
        log.exception("solve failed")
        emit(("error", f"{type(e).__name__}: {e}"))


class ThreadSolver:
    """Runs ``run_job`` in a daemon thread of this process."""

    kind = "thread"

    def __init__(self, solve: SolveFunction | None = None):
        self.solve = solve
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def warm_up(self) -> None:
        pass

    @property
    def busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self, scenario_dict: dict, settings: dict | None = None, warm_start: dict | None = None) -> None:
        """Solve ``scenario_dict``; ``warm_start`` a previous result dict (see ``run_job``)."""
        if self.busy:
            raise RuntimeError("a solve is already running")
        self._stop = threading.Event()
        self._queue = queue.Queue()
        stop = self._stop
        self._thread = threading.Thread(
            target=run_job, args=(scenario_dict, settings, self._queue.put, stop.is_set, self.solve, warm_start),
            name="quadruped-gui-solve", daemon=True)
        self._thread.start()

    def poll(self) -> list[tuple]:
        out = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out

    def cancel(self) -> None:
        self._stop.set()

    def close(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)




def _warm_up() -> None:
    try:
        import cyipopt  # noqa: F401  (the first solve then pays nothing for it)
        from ..nlp import kernels
        kernels.warm_up()  # loaded now (compiled, the first time after installing), not in the first solve
    except Exception:  # reported when a job runs
        log.exception("could not warm up the solver")


def _serve(jobs, out, stop, solve: SolveFunction | None) -> None:
    """Child process: import IPOPT and load the compiled kernels at once (while the user
    edits), then run jobs until ``None`` arrives.  The kernels load beside the jobs, not
    before them, so the loop takes jobs at once; the first time after installing they are
    compiled (about half a minute), and a solve started meanwhile waits for them."""
    exit_with_parent()
    threading.Thread(target=_warm_up, name="solver-warm-up", daemon=True).start()
    while True:
        job = jobs.get()
        if job is None:
            break
        job_id, scenario_dict, settings, warm_start = job
        run_job(scenario_dict, settings, lambda m, j=job_id: out.put((j, m)), stop.is_set, solve, warm_start)


class ProcessSolver:
    """Runs ``run_job`` in a long-lived child process (``spawn``)."""

    kind = "process"

    def __init__(self, solve: SolveFunction | None = None, cancel_grace: float = 0.4):
        self.solve = solve
        self.cancel_grace = cancel_grace
        self._ctx = mp.get_context("spawn")
        self._proc = None
        self._jobs = self._out = self._stop = None
        self._job = 0
        self._busy = False
        self._cancel_deadline: float | None = None
        self._iterations = 0

    def warm_up(self) -> None:
        """Start the child now (it imports the solver while the user edits)."""
        self._ensure()

    def _ensure(self) -> None:
        if self._proc is not None and self._proc.is_alive():
            return
        self._jobs, self._out, self._stop = self._ctx.Queue(), self._ctx.Queue(), self._ctx.Event()
        self._proc = self._ctx.Process(target=_serve, args=(self._jobs, self._out, self._stop, self.solve),
                                       name="quadruped-gui-solver", daemon=True)
        self._proc.start()
        log.info("solver process %s started", self._proc.pid)

    @property
    def busy(self) -> bool:
        return self._busy

    @property
    def pid(self) -> int | None:
        return self._proc.pid if self._proc is not None else None

    def start(self, scenario_dict: dict, settings: dict | None = None, warm_start: dict | None = None) -> None:
        """Solve ``scenario_dict``; ``warm_start`` a previous result dict (see ``run_job``)."""
        if self._busy:
            raise RuntimeError("a solve is already running")
        self._ensure()
        self._stop.clear()
        self._job += 1
        self._jobs.put((self._job, scenario_dict, settings, warm_start))
        self._busy = True
        self._cancel_deadline = None
        self._iterations = 0

    def poll(self) -> list[tuple]:
        out = []
        if self._out is None:
            return out
        while True:
            try:
                job, msg = self._out.get_nowait()
            except queue.Empty:
                break
            except (EOFError, OSError):
                break
            if job != self._job:
                continue
            if msg[0] == "iter":
                self._iterations = msg[1]
            if msg[0] in ("done", "error"):
                self._busy = False
                self._cancel_deadline = None
            out.append(msg)
        if self._busy and self._cancel_deadline is not None and time.monotonic() > self._cancel_deadline:
            out.append(("done", self._stop_child()))
        elif self._busy and not self._proc.is_alive():
            self._busy = False
            out.append(("error", f"the solver process ended unexpectedly (exit code {self._proc.exitcode})"))
        return out

    def _stop_child(self) -> dict:
        """Terminate a child that did not stop in time; the report of the cancelled solve."""
        n = self._iterations
        log.info("solver process %s did not stop within %.1f s of Cancel; terminating it",
                 self.pid, self.cancel_grace)
        self.close(timeout=0.0)
        self._ensure()  # a fresh child for the next solve
        return {"status": "cancelled", "iterations": n,
                "message": f"Cancelled after {n} iteration{'s' if n != 1 else ''} "
                           "(the solver process was stopped mid-iteration)."}

    def cancel(self) -> None:
        """Ask the solve to stop; a child that does not within ``cancel_grace`` s is ended."""
        if self._stop is not None:
            self._stop.set()
        if self._busy and self._cancel_deadline is None:
            self._cancel_deadline = time.monotonic() + self.cancel_grace

    def abandon(self) -> None:
        """This process is ending now: the child is told to end (SIGTERM), not waited for
        (it also ends by itself when this process is gone)."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.is_alive():
            proc.terminate()

    def close(self, timeout: float = 1.0) -> None:
        """Stop the child: cancel, ask it to end, terminate it if it does not in time."""
        proc = self._proc
        if proc is None:
            return
        self._proc = None
        self._busy = False
        self._cancel_deadline = None
        try:
            self._stop.set()
            self._jobs.put(None)
            if timeout > 0:
                proc.join(timeout)
            if proc.is_alive():
                log.info("solver process %s did not stop in %.1f s; terminating it", proc.pid, timeout)
                proc.terminate()
                proc.join(2.0)
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
        finally:
            for q in (self._jobs, self._out):
                try:
                    q.close()
                    q.cancel_join_thread()
                except Exception:
                    pass
            self._jobs = self._out = self._stop = None


def make_solver(kind: str = "process", solve: SolveFunction | None = None):
    """A ``ProcessSolver`` ("process") or ``ThreadSolver`` ("thread") running ``solve``
    (default ``trajopt.solve``)."""
    if kind == "thread":
        return ThreadSolver(solve)
    if kind == "process":
        return ProcessSolver(solve)
    raise ValueError(f"unknown worker kind {kind!r}")
