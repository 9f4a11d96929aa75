"""Many independent solves at once, on local processes or a Dask cluster (display-free).

One code path for both: candidates are submitted to a ``concurrent.futures``-style
executor — ``LocalPool`` (a ``ProcessPoolExecutor`` of ``workers`` processes) on this
machine, or ``distributed.Client(address).get_executor()`` on a Dask cluster — and
their outcomes collected as they finish (``Runner.run``).

Each candidate is a ``Task`` (a scenario file's dict, a time limit).  The function
that turns a task into a result row is injectable (default ``solve_candidate``); on
POSIX it runs in a child forked from the worker (``run_isolated``), so that a
candidate which crashes its process or hangs past its time limit is killed on its own
and becomes a ``failed`` or ``timeout`` row, while the worker goes on with the next.
A local worker process that dies anyway (killed from outside) breaks the pool: the
pool is replaced, the candidates that were running are re-run one at a time, and the
one that breaks it alone gets a ``failed`` row.  On Dask a dead worker's tasks are
re-scheduled by the scheduler, and a task that keeps killing workers ends
``KilledWorker``: a ``failed`` row.

Row statuses: the solve's (``optimal``, ``acceptable``, ``max_iter``, ``infeasible``,
``cancelled``, ``failed``), plus ``invalid`` (the candidate is not a valid scenario or
gait; ``message`` says why), ``timeout`` and ``failed`` (the process died, or an
unexpected error; ``message`` says which).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import pickle
import select
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import InputError

#: Row fields every candidate function returns (``result`` optionally on top).
ROW_FIELDS = ("status", "message", "iterations", "objective", "solve_seconds", "max_violation",
              "max_pos_defect_m", "max_rot_defect_deg", "effort")
CONVERGED = ("optimal", "acceptable")
#: How long past its time limit a candidate's process is given before it is killed, s:
#: the solve stops itself at the limit (``should_stop``); the kill is for a hung process.
KILL_GRACE = 1.0


@dataclass
class Task:
    """One candidate: ``scenario`` a scenario file's dict (``quadruped-gui/scenario@1``),
    ``time_limit`` in s (None: none), ``want_result``: also return the result file's dict,
    ``check``: fill the RK4 defect columns (``check.check_result``, as costly as a small
    solve; NaN without it)."""

    index: int
    scenario: dict
    time_limit: float | None = None
    want_result: bool = False
    check: bool = True
    isolate: bool = True
    payload: dict = field(default_factory=dict)  # free use by custom candidate functions


def row(status: str, message: str = "", **values) -> dict:
    """A result row with every field of ``ROW_FIELDS`` (missing numbers are NaN)."""
    out = {"status": status, "message": message, "iterations": None}
    for k in ROW_FIELDS[3:]:
        out[k] = math.nan
    out.update(values)
    return out


def effort(u: np.ndarray, mass: float, gravity: float, dt: float) -> float:
    """Mean squared contact force in units of the weight: ``dt Σ_k Σ_i |f_i,k / m g|² / t_f``
    (dimensionless; 0.25 for the weight shared by four feet at rest).  ``u`` (K−1, 12) N."""
    w = mass * gravity
    t_f = dt * len(u)
    return float(np.sum((np.asarray(u) / w) ** 2) * dt / t_f)


def solve_candidate(task: Task, should_stop: Callable[[], bool] | None = None) -> dict:
    """Validate and solve one candidate; the row (``ROW_FIELDS``) of its outcome, with the
    largest constraint violation and the worst RK4 position (m) and rotation (degrees)
    defect per step from ``check``.  Never raises for a bad candidate: ``invalid``."""
    from ..verify.check import check_result
    from ..files.results import result_to_dict, validate_result
    from ..files.scenario import scenario_from_dict
    from ..trajopt import SolveOptions, solve

    t0 = time.monotonic()
    try:
        scenario = scenario_from_dict(task.scenario)
        options = SolveOptions(**scenario.extra.get("solver", {}))
    except InputError as e:
        return row("invalid", str(e))
    deadline = None if task.time_limit is None else t0 + task.time_limit

    def stop():
        if deadline is not None and time.monotonic() > deadline:
            return True
        return bool(should_stop and should_stop())

    try:
        result = solve(scenario, options, should_stop=stop)
    except InputError as e:
        return row("invalid", str(e))
    status = result.status
    message = result.message
    if status == "cancelled" and deadline is not None and time.monotonic() > deadline:
        status = "timeout"
        message = f"stopped at the time limit of {task.time_limit:g} s after {result.iterations} iterations"
    rdict = result_to_dict(scenario, result, options)
    pos = rot = math.nan
    if task.check:
        try:
            report = check_result(validate_result(rdict))
            pos, rot = float(np.max(report.pos_defect)), float(np.max(report.rot_defect_deg))
        except (InputError, ValueError, FloatingPointError):
            pass
    out = row(status, message, iterations=int(result.iterations), objective=float(result.objective),
              solve_seconds=float(result.solve_seconds), max_violation=float(result.max_violation),
              max_pos_defect_m=pos, max_rot_defect_deg=rot,
              effort=effort(result.u, scenario.model.mass, scenario.model.gravity, scenario.timing.dt))
    if task.want_result:
        out["result"] = rdict
    return out


# --------------------------------------------------------------------------------------
# Isolation: one forked child per candidate.

_current_child: int | None = None


def _set_parent_death_signal() -> None:
    """Linux: the child gets SIGKILL when the thread that forked it ends (best effort)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - exotic libc
            pass


def run_isolated(fn: Callable[[Task], dict], task: Task) -> dict:
    """``fn(task)`` in a forked child; its row, or a ``timeout`` row if it is still
    running ``KILL_GRACE`` s past ``task.time_limit`` (it is then killed), or a
    ``failed`` row if the child dies (signal, exit without an answer)."""
    global _current_child
    rfd, wfd = os.pipe()
    with _fork_lock:
        pid = os.fork()
    if pid == 0:  # the child: answer through the pipe, never return
        code = 0
        try:
            os.close(rfd)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            _set_parent_death_signal()
            try:
                out = fn(task)
            except BaseException as e:  # noqa: BLE001 - reported as the row
                out = row("failed", f"{type(e).__name__}: {e}")
            data = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
            view = memoryview(len(data).to_bytes(8, "little") + data)
            while view:
                n = os.write(wfd, view)
                view = view[n:]
        except BaseException:  # noqa: BLE001
            code = 1
        finally:
            os._exit(code)
    _current_child = pid
    os.close(wfd)
    buf = bytearray()
    need = None
    status = None  # the child's wait status once it has ended
    limit = None if task.time_limit is None else task.time_limit + KILL_GRACE
    t0 = time.monotonic()
    timed_out = False
    try:
        while True:
            wait = 0.1
            if limit is not None:
                left = limit - (time.monotonic() - t0)
                if left <= 0:
                    timed_out = True
                    break
                wait = min(wait, left)
            ready, _, _ = select.select([rfd], [], [], wait)
            chunk = os.read(rfd, 1 << 16) if ready else None
            if chunk:
                buf += chunk
                if need is None and len(buf) >= 8:
                    need = 8 + int.from_bytes(buf[:8], "little")
            # Complete, or the child has ended: do not wait for EOF (a child forked by
            # another thread of this worker may hold a copy of the pipe's write end).
            if need is not None and len(buf) >= need:
                break
            if chunk == b"":
                break
            if status is None:
                done_pid, st = os.waitpid(pid, os.WNOHANG)
                if done_pid == pid:
                    status = st
            elif not ready:
                break  # ended and nothing more to read
    finally:
        os.close(rfd)
        if timed_out:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:  # pragma: no cover - just ended
                pass
        if status is None:
            _, status = os.waitpid(pid, 0)
        _current_child = None
    if timed_out:
        return row("timeout", f"killed: still running {limit:g} s after it started "
                              f"(time limit {task.time_limit:g} s)")
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            name = signal.Signals(sig).name
        except ValueError:  # pragma: no cover
            name = str(sig)
        return row("failed", f"the process solving this candidate died ({name})")
    try:
        if need is None or len(buf) < need:
            raise EOFError
        return pickle.loads(bytes(buf[8:need]))
    except Exception:  # noqa: BLE001 - a truncated answer
        return row("failed", f"the process solving this candidate exited with code "
                             f"{os.WEXITSTATUS(status)} without an answer")


_fork_lock = threading.Lock()


def _preload() -> None:
    """Import the solver once per worker, so that forked children start solving at once.
    Under ``_fork_lock``: a child forked while another thread of a (Dask) worker holds an
    import lock would deadlock on that module."""
    with _fork_lock:
        from ..verify import check
        from ..files import results
        from .. import trajopt  # noqa: F401
        import cyipopt  # noqa: F401
        from ..nlp import kernels
        kernels.warm_up()  # loaded once per worker (forked children inherit them)


def execute(fn: Callable[[Task], dict], task: Task) -> dict:
    """What a worker runs: ``fn(task)``, in a forked child when ``task.isolate`` (POSIX)."""
    _preload()
    if task.isolate and hasattr(os, "fork"):
        return run_isolated(fn, task)
    try:
        return fn(task)
    except Exception as e:  # noqa: BLE001 - reported as the row
        return row("failed", f"{type(e).__name__}: {e}")


# --------------------------------------------------------------------------------------
# Executors.


def _worker_init() -> None:
    """Local pool workers: Ctrl-C is the main process's business; on SIGTERM, kill the
    candidate being solved and exit."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def term(signum, frame):  # pragma: no cover - runs in the worker
        if _current_child is not None:
            try:
                os.kill(_current_child, signal.SIGKILL)
            except ProcessLookupError:
                pass
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, term)
    _preload()


class LocalPool(cf.ProcessPoolExecutor):
    """A ``ProcessPoolExecutor`` of ``workers`` processes (default: all cores) that can be
    stopped at once (``terminate``: running candidates are killed)."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        super().__init__(max_workers=self.workers, initializer=_worker_init)

    @property
    def slots(self) -> int:
        return self.workers

    def terminate(self) -> None:
        procs = list(getattr(self, "_processes", {}).values())  # no public API before 3.14
        for p in procs:
            try:
                p.terminate()
            except (OSError, AttributeError):  # pragma: no cover
                pass
        self.shutdown(wait=True, cancel_futures=True)


CONNECT_TIMEOUT = 10.0  # s to reach a Dask scheduler


def dask_client(address: str, timeout: float | None = None):
    """A ``distributed.Client`` connected to the scheduler at ``address`` (``tcp://host:port``);
    ``InputError`` naming ``--scheduler`` when none answers."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a dependency
        raise InputError("--scheduler: the 'distributed' package is not installed") from None
    try:
        return Client(address, timeout=f"{timeout or CONNECT_TIMEOUT}s")
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"--scheduler: cannot connect to {address!r} ({e})") from None


def slots_of(executor) -> int:
    """How many candidates the executor runs at once (local workers, or Dask threads)."""
    if hasattr(executor, "slots"):
        return int(executor.slots)
    client = getattr(executor, "_client", None)
    if client is not None:
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:  # noqa: BLE001 - cluster unreachable: submit a few anyway
            return 1
    return int(getattr(executor, "_max_workers", 1) or 1)


def stop_executor(executor) -> None:
    """Stop an executor at once: a ``LocalPool`` kills its running candidates; any other
    (a Dask ``ClientExecutor``) cancels its futures."""
    if hasattr(executor, "terminate"):
        executor.terminate()
    else:
        executor.shutdown(wait=False)


# --------------------------------------------------------------------------------------
# The runner.


class Runner:
    """Runs tasks on an executor and collects their rows as they finish.

    ``executor``: one you own (it is kept open), or None to have ``make_executor()``
    (default: a ``LocalPool`` of ``workers``) build one, replaced if it breaks, stopped
    at once by a stop (local: running candidates are killed; Dask: they are cancelled
    and end within their time limit) and shut down by ``close``.  With an executor of
    your own, a stop only cancels what has not started.  ``fn(task) -> row`` is the
    candidate function (picklable: a module-level function).  At most
    ``slots_of(executor)`` tasks are outstanding, so that a stop or a dead worker loses
    no more than the candidates running.
    """

    def __init__(self, executor=None, workers: int | None = None, fn: Callable[[Task], dict] = solve_candidate,
                 make_executor: Callable[[], object] | None = None):
        self.fn = fn
        self.own = executor is None
        self.make_executor = make_executor or (lambda: LocalPool(workers))
        self.executor = executor if executor is not None else self.make_executor()

    def close(self) -> None:
        if self.own and self.executor is not None:
            self.executor.shutdown(wait=True)
            self.executor = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _renew(self) -> None:
        try:
            self.executor.shutdown(wait=False)
        except Exception:  # noqa: BLE001 - already broken
            pass
        self.executor = self.make_executor()

    def run(self, tasks, on_row: Callable[[Task, dict], None] | None = None,
            should_stop: Callable[[], bool] | None = None, poll: float = 0.2) -> tuple[dict, bool]:
        """Run ``tasks``; returns ``({index: row}, stopped)``.  ``on_row(task, row)`` is
        called in this thread as each finishes; ``should_stop()`` (polled every ``poll`` s)
        True stops at once: queued tasks are cancelled, running local ones killed."""
        if self.executor is None:
            self.executor = self.make_executor()
        pending = deque(tasks)
        suspects: deque = deque()  # running when a local worker died: re-run one at a time
        alone: set = set()         # indices re-run alone
        outstanding: dict = {}
        rows: dict = {}

        def finish(task, r):
            rows[task.index] = r
            if on_row is not None:
                on_row(task, r)

        while pending or suspects or outstanding:
            if should_stop is not None and should_stop():
                for fut in outstanding:
                    fut.cancel()
                if self.own:  # an executor of ours: stop it (a new one is made by the next run)
                    stop_executor(self.executor)
                    self.executor = None
                return rows, True
            if suspects:
                if not outstanding:
                    task = suspects.popleft()
                    alone.add(task.index)
                    outstanding[self.executor.submit(execute, self.fn, task)] = task
            elif not any(t.index in alone for t in outstanding.values()):
                limit = slots_of(self.executor)
                while pending and len(outstanding) < limit:
                    task = pending.popleft()
                    outstanding[self.executor.submit(execute, self.fn, task)] = task
            done, _ = cf.wait(list(outstanding), timeout=poll, return_when=cf.FIRST_COMPLETED)
            broken = []
            for fut in done:
                task = outstanding.pop(fut)
                try:
                    r = fut.result()
                except cf.BrokenExecutor:
                    broken.append(task)
                    continue
                except cf.CancelledError:
                    r = row("failed", "cancelled by the cluster")
                except Exception as e:  # noqa: BLE001 - e.g. KilledWorker, a lost connection
                    r = row("failed", f"{type(e).__name__}: {e}")
                finish(task, r)
            if broken:
                # Every task of the dead pool is lost; those that ran alone are the culprits.
                for fut, task in outstanding.items():
                    if fut.done() and not fut.cancelled() and fut.exception() is None:
                        finish(task, fut.result())
                    else:
                        broken.append(task)
                outstanding.clear()
                if not self.own:  # not ours to replace: the rest cannot run
                    for task in [*broken, *suspects, *pending]:
                        finish(task, row("failed", "a worker process died and broke the executor"))
                    return rows, False
                for task in broken:
                    if len(broken) == 1 or task.index in alone:
                        finish(task, row("failed", "the worker process solving this candidate died"))
                    else:
                        suspects.append(task)
                self._renew()
        return rows, False
