"""Work on a plan that is too slow for the Tk thread, and what it found, kept with the plan.

``Background(widget)`` runs a function in a daemon thread and calls ``on_done(value)``
(or ``on_error(exception)``) back on the Tk thread, from an ``after()`` loop that runs
only while jobs are pending. Worker threads never touch widgets.

``plan_validated(plan)`` (the result with its numpy arrays) and ``plan_check(plan)``
(``check.check_result``: every constraint group re-evaluated and the RK4 fidelity per
step, the slow part: seconds for thousands of knots) are computed once per plan and
kept in ``plan.extra``, so the timeline, the solve report and the exports share them.

The check itself runs in a separate process (``Checker``: one spawned child per
window process, started on first use or by ``warm_up_checker``), not in the daemon
thread: numpy on thousands of knots holds the GIL long enough to starve the Tk
thread (after cancelling a 1001-knot solve, the window answered only after 1 to 6 s
while the attempt was checked in a thread).  The thread only waits for the child.
Where no child can be started the thread computes it as before.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import queue
import threading
import tkinter as tk
from typing import Callable

from ..verify.check import CheckReport, check_result
from ..outputs.export import validated
from .processes import exit_with_parent

log = logging.getLogger(__name__)

POLL_MS = 40
_locks_guard = threading.Lock()


def _lock_of(plan, what: str) -> threading.Lock:
    """The plan's lock for computing ``what`` ("validated", "check"): one each, so that a
    panel asking for the (quick) validated arrays on the Tk thread never waits for the
    check (20 s on a 2001-knot plan, which froze the window that long)."""
    with _locks_guard:
        key = f"_lock_{what}"
        lock = plan.extra.get(key)
        if lock is None:
            lock = plan.extra[key] = threading.Lock()
        return lock


def plan_validated(plan) -> dict:
    """The plan's result validated (``results.validate_result``: arrays, scenario);
    ``InputError`` when it is not a full result (kept, so it is raised again)."""
    with _lock_of(plan, "validated"):
        if "validated" not in plan.extra:
            try:
                plan.extra["validated"] = validated(plan.result)
            except Exception as e:  # InputError, or a malformed dict
                plan.extra["validated"] = e
        v = plan.extra["validated"]
    if isinstance(v, Exception):
        raise v
    return v


def _check_of_result(result: dict) -> CheckReport:
    """In the checker child: ``check_result`` of a result dict (as the window holds it)."""
    return check_result(validated(result))




class Checker:
    """One spawned child process that runs ``check_result`` for the window's threads."""

    def __init__(self):
        self._pool = None
        self._failed = False
        self._guard = threading.Lock()

    def _get(self):
        with self._guard:
            if self._pool is None and not self._failed:
                try:
                    self._pool = mp.get_context("spawn").Pool(1, initializer=exit_with_parent)
                except (OSError, ValueError, RuntimeError) as e:  # no processes here: threads it is
                    log.info("no checker process (%s); checking in a thread", e)
                    self._failed = True
            return self._pool

    def warm_up(self) -> None:
        """Start the child now (its imports take about a second), without waiting."""
        pool = self._get()
        if pool is not None:
            pool.apply_async(int, (0,))

    def abandon(self) -> None:
        """This process is ending now: the child is told to end (SIGTERM), not waited for
        (one still importing would reach its parent watch only after its imports)."""
        pool = self._pool  # kept referenced: dropping a pool runs its (blocking) finaliser
        for proc in getattr(pool, "_pool", ()):  # the pool's worker processes
            try:
                proc.terminate()
            except (OSError, AttributeError, ValueError):
                pass

    def call(self, fn: Callable, *args):
        """``fn(*args)`` (a module-level function) computed in the child, the calling
        thread waiting without holding the GIL; in this thread where there is no child."""
        pool = self._get()
        if pool is None:
            return fn(*args)
        try:
            return pool.apply_async(fn, args).get()
        except (OSError, EOFError, ValueError, AssertionError) as e:  # the child is gone (closing)
            log.info("checker process failed (%s); computing in this thread", e)
            return fn(*args)

    def check(self, result: dict) -> CheckReport:
        """``check_result`` of ``result``, in the child."""
        return self.call(_check_of_result, result)


_CHECKER = Checker()


def warm_up_checker() -> None:
    _CHECKER.warm_up()


def abandon_checker() -> None:
    """The window's process is ending now: its checker child is told to end."""
    _CHECKER.abandon()


def _slim(d: dict) -> dict:
    """A validated result without its per-knot lists (``arrays`` holds them as numpy
    arrays) and multipliers: what ``check_result`` reads, quick to pickle.  Pickling the
    lists of a 1001-knot plan held the GIL (and the Tk thread) for about 0.1 s."""
    return {k: v for k, v in d.items()
            if k != "multipliers" and not (isinstance(v, list) and len(v) > 16)}


def plan_check(plan) -> CheckReport:
    """``check.check_result`` of the plan (the same figures ``quadruped-gui check`` prints),
    computed once (in the checker process) and kept with the plan."""
    d = plan_validated(plan)  # a result that is not a full one raises here, as before
    with _lock_of(plan, "check"):
        if "check" not in plan.extra:
            plan.extra["check"] = _CHECKER.check(_slim(d))
        return plan.extra["check"]


def fidelity_of(report: CheckReport) -> dict:
    """``check.step_defects``'s dict from a check report."""
    return {"position": report.pos_defect, "rotation_deg": report.rot_defect_deg, "rate": report.rate_defect}


class Job:
    def __init__(self, on_done, on_error):
        self.on_done, self.on_error = on_done, on_error
        self.cancelled = False
        self.finished = False

    def cancel(self) -> None:
        self.cancelled = True


class Background:
    """Daemon-thread jobs whose results are delivered on the Tk thread of ``widget``."""

    def __init__(self, widget, poll_ms: int = POLL_MS):
        self.widget = widget
        self.poll_ms = poll_ms
        self._queue: queue.Queue = queue.Queue()
        self._pending = 0
        self._job = None
        self._closed = False

    def run(self, fn: Callable[[], object], on_done: Callable[[object], None],
            on_error: Callable[[BaseException], None] | None = None) -> Job:
        job = Job(on_done, on_error)

        def work():
            try:
                value, ok = fn(), True
            except BaseException as e:  # delivered to on_error on the Tk thread
                value, ok = e, False
            self._queue.put((job, ok, value))

        self._pending += 1
        threading.Thread(target=work, daemon=True, name="quadruped-gui background").start()
        self._arm()
        return job

    @property
    def busy(self) -> bool:
        return self._pending > 0

    def _arm(self) -> None:
        if self._job is None and not self._closed:
            try:
                self._job = self.widget.after(self.poll_ms, self._poll)
            except tk.TclError:  # the widget is gone
                self._closed = True

    def _poll(self) -> None:
        self._job = None
        while True:
            try:
                job, ok, value = self._queue.get_nowait()
            except queue.Empty:
                break
            self._pending -= 1
            job.finished = True
            if job.cancelled:
                continue
            try:
                if ok:
                    job.on_done(value)
                elif job.on_error is not None:
                    job.on_error(value)
                else:
                    log.error("background job failed: %r", value)
            except Exception:
                log.exception("a background job's callback failed")
        if self._pending > 0:
            self._arm()

    def wait(self, timeout: float = 60.0) -> bool:
        """Run the Tk loop until no job is pending (tests, benchmarks); False on timeout."""
        import time

        end = time.monotonic() + timeout
        while True:
            self.widget.update()  # may start a job (a panel's deferred work at idle)
            if self._pending == 0:
                return True
            if time.monotonic() >= end:
                return False
            time.sleep(0.005)

    def close(self) -> None:
        self._closed = True
        if self._job is not None:
            try:
                self.widget.after_cancel(self._job)
            except tk.TclError:
                pass
            self._job = None
