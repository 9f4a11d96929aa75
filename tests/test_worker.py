"""The solve worker's protocol, with a fake solver (the real one is exercised by the GUI
tests marked slow)."""

import time

import pytest

from quadruped_gui.gui.document import default_scenario
from quadruped_gui.gui.worker import ProcessSolver, ThreadSolver, make_solver, run_job



def scenario_dict():
    return default_scenario().to_dict()


def fake_solve(scenario, progress=None, should_stop=None, options=None):
    """Three iterations, then a converged result; stops early when asked."""
    for k in range(3):
        if should_stop and should_stop():
            return {"status": "cancelled", "iterations": k, "message": "", "name": scenario.name}
        progress(k, 10.0 ** -k, 1.0)
        time.sleep(0.01)
    return {"status": "optimal", "iterations": 3, "message": "", "name": scenario.name}


def stubborn_solve(scenario, progress=None, should_stop=None, options=None):
    """Never looks at should_stop (like one very long IPOPT iteration)."""
    progress(0, 1.0, 1.0)
    time.sleep(60)
    return {"status": "optimal"}


def broken_solve(scenario, progress=None, should_stop=None, options=None):
    raise RuntimeError("boom")


def collect(worker, timeout=30.0):
    out = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        out += worker.poll()
        if out and out[-1][0] in ("done", "error"):
            return out
        time.sleep(0.01)
    raise AssertionError(f"no end message in {timeout} s: {out}")


def test_run_job_messages():
    msgs = []
    run_job(scenario_dict(), None, msgs.append, lambda: False, solve=fake_solve)
    assert [m[0] for m in msgs] == ["iter", "iter", "iter", "done"]
    assert msgs[1] == ("iter", 1, 0.1, 1.0) and msgs[-1][1]["status"] == "optimal"


def test_run_job_reports_bad_input_and_crashes_as_errors():
    msgs = []
    bad = scenario_dict()
    bad["timing"]["dt"] = 0.033
    run_job(bad, None, msgs.append, lambda: False, solve=fake_solve)
    assert msgs[-1][0] == "error" and "dt" in msgs[-1][1]
    msgs.clear()
    run_job(scenario_dict(), None, msgs.append, lambda: False, solve=broken_solve)
    assert msgs == [("error", "RuntimeError: boom")]


def test_thread_solver():
    w = ThreadSolver(fake_solve)
    w.start(scenario_dict())
    msgs = collect(w)
    assert msgs[-1][0] == "done" and not w.busy
    w.close()


def test_make_solver():
    assert isinstance(make_solver("thread"), ThreadSolver)
    assert isinstance(make_solver("process"), ProcessSolver)
    with pytest.raises(ValueError):
        make_solver("fibre")


def test_process_solver_runs_jobs_and_is_reused():
    w = ProcessSolver(fake_solve)
    try:
        w.start(scenario_dict())
        assert w.busy
        msgs = collect(w)
        assert [m[0] for m in msgs] == ["iter"] * 3 + ["done"]
        pid = w.pid
        w.start(scenario_dict())
        assert collect(w)[-1][1]["status"] == "optimal" and w.pid == pid
    finally:
        w.close()
    assert w.pid is None


def test_process_solver_cancel_terminates_a_child_that_does_not_stop():
    w = ProcessSolver(stubborn_solve, cancel_grace=0.3)
    try:
        w.start(scenario_dict())
        end = time.monotonic() + 30
        seen = []
        while not seen and time.monotonic() < end:
            seen = [m for m in w.poll() if m[0] == "iter"]
            time.sleep(0.01)
        assert seen
        old = w._proc
        t0 = time.monotonic()
        w.cancel()
        msgs = collect(w, timeout=5)
        assert time.monotonic() - t0 < 3.0  # the stubborn solve never ends by itself
        assert msgs[-1][0] == "done" and msgs[-1][1]["status"] == "cancelled"
        assert not old.is_alive() and not w.busy
        assert w._proc is not None and w._proc.is_alive()  # a fresh child for the next solve
    finally:
        w.close()


def test_process_solver_close_during_a_solve_ends_the_child():
    w = ProcessSolver(stubborn_solve)
    w.start(scenario_dict())
    proc = w._proc
    time.sleep(0.2)
    t0 = time.monotonic()
    w.close(timeout=0.5)
    assert not proc.is_alive() and time.monotonic() - t0 < 4.0


def test_the_worker_and_the_document_need_no_display():
    import subprocess
    import sys

    code = ("import sys, quadruped_gui.gui.worker, quadruped_gui.gui.document, quadruped_gui.cli; "
            "print('tkinter' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_the_solver_process_serves_a_job_while_its_kernels_are_still_loading(monkeypatch):
    # The kernels load in a thread beside the job loop (the first time after installing
    # they are compiled, about half a minute): the loop takes a job meanwhile and answers
    # it (a solve that needs the kernels waits for them).  Here the warm-up never finishes
    # until the job is done.
    import queue
    import threading

    from quadruped_gui.gui import worker
    from quadruped_gui.nlp import kernels

    loading, release = threading.Event(), threading.Event()

    def slow_warm_up():
        loading.set()
        release.wait(30)

    monkeypatch.setattr(kernels, "warm_up", slow_warm_up)
    jobs, out, stop = queue.Queue(), queue.Queue(), threading.Event()
    serving = threading.Thread(target=worker._serve, args=(jobs, out, stop, fake_solve), daemon=True)
    serving.start()
    try:
        assert loading.wait(10)
        jobs.put((1, scenario_dict(), None, None))
        messages = []
        while not messages or messages[-1][1][0] not in ("done", "error"):
            messages.append(out.get(timeout=10))
        assert messages[-1] == (1, ("done", messages[-1][1][1])) and messages[-1][1][1]["status"] == "optimal"
        assert not release.is_set()  # done while the warm-up was still running
    finally:
        release.set()
        jobs.put(None)
        serving.join(10)
    assert not serving.is_alive()


def test_run_job_says_when_the_kernels_are_compiled_first(monkeypatch):
    # the first solve after installing waits for the kernels' compilation: a note first
    from quadruped_gui.nlp import kernels, kernels_aot
    monkeypatch.setattr(kernels, "_mode", None)
    monkeypatch.setattr(kernels_aot, "failed", lambda: False)
    for built in (False, True):
        monkeypatch.setattr(kernels_aot, "built", lambda built=built: built)
        msgs = []
        run_job(scenario_dict(), None, msgs.append, lambda: False, solve=fake_solve)
        kinds = [m[0] for m in msgs]
        if built:
            assert kinds == ["iter", "iter", "iter", "done"]
        else:
            assert kinds == ["note", "iter", "iter", "iter", "done"]
            assert "compiling the solver's kernels" in msgs[0][1]
