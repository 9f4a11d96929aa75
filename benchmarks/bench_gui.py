"""GUI benchmark: Tk latency during the long solve, cancel latency, frame drawing, replay
timing and start-up time. Runs on $DISPLAY, or on a virtual X server it starts itself.

    python benchmarks/bench_gui.py                 # everything (about 3 minutes)
    python benchmarks/bench_gui.py --no-long       # skip the 20 s trot solves
    python benchmarks/bench_gui.py --thread 20     # also measure a worker *thread* for 20 s
    python benchmarks/bench_gui.py --screenshots docs/screenshots   # only the screenshots
    python benchmarks/bench_gui.py --screenshots docs/screenshots --only terrain   # the terrain ones
    python benchmarks/bench_gui.py --screenshots docs/screenshots --only robots   # only the robots' screenshots
    python benchmarks/bench_gui.py --screenshots docs/screenshots --only solver   # the Solver tab
    python benchmarks/bench_gui.py --cancel-check  # only: Cancel, the plan check in a process vs a thread
    python benchmarks/bench_gui.py --live          # only: live edit → new plan, where the time goes
    python benchmarks/bench_gui.py --frames [--profile 300]   # only: frame draw, timeline / overlays
    python benchmarks/bench_gui.py --frames --robot unitree_go2   # the same with a robot's legs
    python benchmarks/bench_gui.py --legs          # only: the 3D frame, the seed against robots with knees
    python benchmarks/bench_gui.py --startup [OTHER_TREE]   # only: start-up, median of 5 (and the ratio)

Targets: Tk latency p99 < 50 ms while the 20 s, dt 0.01
trot solves; Cancel within 1 s; a frame in < 5 ms (median) with the overlays off; replay
≥ 30 fps with the timeline visible and within 2 % of real time at 1×; a usable window
(mapped, first frame drawn, F5 accepted) within 1.0 s of the command. The replay is measured with the timeline hidden and shown, and
the 3D overlays off and on, in the same run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # xdisplay.py: the virtual X server helper


def long_trot():
    from quadruped_gui.schedule.gait import GaitGrid, Timing
    from quadruped_gui.files.scenario import Pose, Scenario
    from quadruped_gui.srbd import Model

    timing = Timing(20.0, 1.0, 0.5, 0.01)
    grid = GaitGrid.from_presets(timing, ["trot"] * 20)
    return Scenario("trot 20 s", Model(), timing, Pose((1, 1, 0.42)), Pose((3, 1, 0.42)), grid)


def percentile(values, q) -> float:
    return float(np.percentile(np.asarray(values) * 1000.0, q)) if values else float("nan")


class Probe:
    """Schedules ``after(10)`` callbacks back to back and records how late each runs."""

    def __init__(self, root, period_ms: int = 10):
        self.root, self.period = root, period_ms
        self.late: list[float] = []
        self.on = False

    def start(self):
        self.on = True
        self._arm()

    def _arm(self):
        due = time.perf_counter() + self.period / 1000.0

        def fire():
            self.late.append(max(0.0, time.perf_counter() - due))
            if self.on:
                self._arm()

        self.root.after(self.period, fire)

    def stop(self):
        self.on = False


def run_until(root, cond, timeout: float) -> bool:
    """Run the real Tk main loop until ``cond()`` holds (checked every 20 ms)."""
    result = {"ok": False}
    end = time.monotonic() + timeout

    def check():
        if cond():
            result["ok"] = True
            root.quit()
        elif time.monotonic() > end:
            root.quit()
        else:
            root.after(20, check)

    root.after(20, check)
    root.mainloop()
    return result["ok"]


def wait_for_window(name: str = "quadruped-gui", timeout: float = 20.0) -> None:
    """Return once a visible window of that name is mapped. Polls every 20 ms: xdotool's
    own ``--sync`` sleeps 0.5 s between tries, which rounded start-ups up by up to 0.5 s."""
    deadline = time.perf_counter() + timeout
    while subprocess.run(["xdotool", "search", "--onlyvisible", "--name", name],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode != 0:
        if time.perf_counter() > deadline:
            raise TimeoutError(f"no visible window {name!r} within {timeout:g} s")
        time.sleep(0.02)


# Run in a fresh interpreter with a tree's package first on sys.path: opens the window as
# ``python -m quadruped_gui`` does (``app.run``), and prints, as ``time.monotonic()``
# stamps (one clock for every process), when the window was mapped, when the first frame
# was drawn (every idle task done: geometry, the 3D view's drawing) with the 3D view
# holding a robot, and when F5 was accepted (its binding ran: the app left its idle
# state). Then it cancels and closes.
STARTUP_CHILD = r"""
import json, sys, time, tkinter as tk
from quadruped_gui import app as A
marks = {}
init = A.App.__init__
def wrapped(self, root, *a, **k):
    init(self, root, *a, **k)
    app = self
    def mapped(e):
        if e.widget is root and "mapped" not in marks:
            marks["mapped"] = time.monotonic()
            root.after(0, drawn)
    def drawn():
        root.update_idletasks()
        if not app.view.canvas3d.canvas.find_all():
            root.after(5, drawn)
            return
        marks["drawn"] = time.monotonic()
        (root.focus_get() or root).event_generate("<F5>", when="now")
        if app.state.name != "IDLE":
            marks["f5"] = time.monotonic()
        print(json.dumps(marks), flush=True)
        app.cancel_solve()
        root.after(50, app.quit)
    root.bind("<Map>", mapped, add="+")
A.App.__init__ = wrapped
sys.exit(A.main([]))
"""


def startup_once(tree: Path) -> dict[str, float]:
    """Seconds from the command to: mapped, first frame drawn, F5 accepted (``ready``)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-c", STARTUP_CHILD], cwd=tree, env=env, capture_output=True,
                         text=True, timeout=60)
    import json
    line = next((ln for ln in out.stdout.splitlines() if ln.startswith("{")), None)
    if line is None:
        raise RuntimeError(f"start-up run in {tree} printed no times: {out.stderr[-400:]}")
    marks = {k: v - t0 for k, v in json.loads(line).items()}
    marks["ready"] = max(marks["drawn"], marks.get("f5", float("inf")))
    return marks


def measure_startup(trees=(ROOT,), runs: int = 5) -> dict[Path, list[dict]]:
    """``runs`` start-ups of each tree, interleaved (the shared machine's load falls on
    each alike)."""
    res: dict[Path, list[dict]] = {Path(t): [] for t in trees}
    for _ in range(runs):
        for tree in res:
            res[tree].append(startup_once(tree))
    return res


def startup_rows(res: dict[Path, list[dict]]) -> list[tuple]:
    rows = []
    med = {}
    for tree, runs in res.items():
        med[tree] = {k: statistics.median(r[k] for r in runs) for k in ("mapped", "drawn", "ready")}
        label = "this tree" if tree == ROOT else str(tree)
        rows.append((f"start-up, {label}: mapped / first frame / F5 accepted (median of {len(runs)})",
                     f"{med[tree]['mapped']:.2f} / {med[tree]['drawn']:.2f} / {med[tree]['ready']:.2f} s",
                     "ready ≤ 1.0 s"))
        rows.append(("  each run's F5 accepted", " ".join(f"{r['ready']:.2f}" for r in runs), ""))
    trees = list(res)
    for other in trees[1:]:
        rows.append((f"start-up ratio {other} / {trees[0]} (F5 accepted)",
                     f"{med[other]['ready'] / med[trees[0]]['ready']:.2f}", ""))
    return rows


def solve_in_app(app, scenario, timeout=300.0):
    app.load(scenario, None)
    assert app.start_solve(), app.outcome
    from quadruped_gui.gui.logic import AppState
    ok = run_until(app.root, lambda: app.state is AppState.DONE, timeout)
    return ok


def long_solve_latency(app, thread_window: float | None = None):
    """Latency during the long trot; with ``thread_window`` stop (cancel) after that many s."""
    from quadruped_gui.gui.logic import AppState

    probe = Probe(app.root)
    app.load(long_trot(), None)
    t0 = time.perf_counter()
    assert app.start_solve()
    probe.start()
    if thread_window:
        run_until(app.root, lambda: time.perf_counter() - t0 > thread_window, thread_window + 5)
        probe.stop()
        tc = time.perf_counter()
        app.cancel_solve()
        run_until(app.root, lambda: app.state is AppState.DONE, 120)
        return probe.late, time.perf_counter() - t0, app.outcome, time.perf_counter() - tc
    run_until(app.root, lambda: app.state is AppState.DONE, 600)
    probe.stop()
    return probe.late, time.perf_counter() - t0, app.outcome, None


def cancel_latency(app, after_iterations: int = 3) -> tuple[float, str]:
    from quadruped_gui.gui.logic import AppState

    app.load(long_trot(), None)
    assert app.start_solve()
    run_until(app.root, lambda: app.solve_panel.session.iteration >= after_iterations, 300)
    t0 = time.perf_counter()
    app.cancel_solve()
    run_until(app.root, lambda: app.state is AppState.DONE, 60)
    return time.perf_counter() - t0, app.outcome


def cancel_then_check(app, trials: int = 5) -> list[tuple]:
    """Cancel a 10 s trot at dt 0.01 (K = 1001) after its first iteration, with the plan
    check (RK4 fidelity of the cancelled attempt) in the checker process and, for
    comparison in the same run, in a thread of the window's process: Cancel → idle
    and the Tk latency over the 3 s after Cancel (medians over the trials)."""
    from quadruped_gui.gui.logic import AppState
    from quadruped_gui.schedule.gait import GaitGrid, Timing
    from quadruped_gui.gui import background
    from quadruped_gui.files.scenario import Pose, Scenario
    from quadruped_gui.srbd import Model

    timing = Timing(10.0, 1.0, 0.5, 0.01)
    scn = Scenario("trot 10 s", Model(), timing, Pose((1, 1, 0.42)), Pose((3, 1, 0.42)),
                   GaitGrid.from_presets(timing, ["trot"] * 10))
    background._CHECKER.warm_up()
    run_until(app.root, lambda: False, 2.0)
    res = {"process": [], "thread": []}
    for _ in range(trials):
        for mode in res:
            background._CHECKER._failed = mode == "thread"  # no child: the thread computes it
            pool, background._CHECKER._pool = background._CHECKER._pool, None
            app.load(scn, None)
            assert app.start_solve()
            run_until(app.root, lambda: app.solve_panel.session.iteration >= 1, 300)
            probe = Probe(app.root)
            probe.start()
            t0 = time.perf_counter()
            app.cancel_solve()
            run_until(app.root, lambda: app.state is AppState.DONE, 60)
            idle = time.perf_counter() - t0
            run_until(app.root, lambda: time.perf_counter() - t0 > 3.0, 10)
            probe.stop()
            res[mode].append((idle, percentile(probe.late, 50), percentile(probe.late, 99),
                              percentile(probe.late, 100)))
            background._CHECKER._pool = pool
            background._CHECKER._failed = False
    rows = []
    for mode, runs in res.items():
        med = [statistics.median(r[i] for r in runs) for i in range(4)]
        rows.append((f"Cancel at iteration 1 of a 1001-knot trot, check in a {mode}: Cancel → idle; "
                     "Tk latency p50 / p99 / max over 3 s", f"{med[0] * 1000:.0f} ms; {med[1]:.1f} / {med[2]:.1f} / "
                     f"{med[3]:.1f} ms", f"median of {trials}"))
    return rows


def frame_times(app, n: int = 300) -> list[float]:
    traj = app.doc.plan.trajectory
    out = []
    for t in np.linspace(0.0, traj.duration, n):
        t0 = time.perf_counter()
        app.replay_bar.seek(float(t))  # the 3D view and the grid's playhead
        app.root.update_idletasks()  # Tk repaints the canvas here
        out.append(time.perf_counter() - t0)
    return out


def replay_timing(app, speed: str = "normal"):
    rb = app.replay_bar
    rb.set_speed(speed)
    rb.play(from_start=True)
    run_until(app.root, lambda: not rb.playing, 120)
    st = rb.stats
    wall = st["wall_end"] - st["wall_start"]
    expected = app.doc.plan.trajectory.duration / st["speed"]
    return st["frames"] / wall, (wall - expected) / expected, wall, expected


def panel_configurations(app):
    """Frame time and replay fps with the timeline hidden / shown and the overlays off /
    on (forces, pyramids, support, CoM, swing paths and the ghost of the previous plan),
    and the full timeline redraws counted meanwhile (0 expected: only the cursor moves)."""
    from quadruped_gui.scene.scene3d import OVERLAYS

    tp, view = app.timeline_panel, app.view
    rows = []
    for timeline_on, overlays_on in ((False, False), (True, False), (False, True), (True, True)):
        app.lower.select(1 if timeline_on else 0)  # the Timeline tab, or the gait grid's
        for name in OVERLAYS:
            view.overlay_vars[name].set(overlays_on)
        view.overlays_changed()
        run_until(app.root, lambda: False, 0.5)  # the layout settles, the figure is drawn
        draws = tp.full_draws
        ft = frame_times(app)
        fps, err, wall, expected = replay_timing(app, "normal")
        label = (f"timeline {'shown' if timeline_on else 'hidden'}, overlays {'on' if overlays_on else 'off'}")
        rows.append((f"{label}: frame draw median / p95", f"{percentile(ft, 50):.2f} / {percentile(ft, 95):.2f} ms",
                     "< 5 ms median" if not overlays_on else ""))
        rows.append((f"{label}: replay at 1× fps, real-time error, full timeline draws",
                     f"{fps:.0f} fps, {100 * err:+.2f} %, {tp.full_draws - draws}",
                     "≥ 30 fps" if timeline_on else ""))
    for name in OVERLAYS:
        view.overlay_vars[name].set(False)
    view.overlays_changed()
    app.lower.select(1)
    run_until(app.root, lambda: False, 0.5)
    # The timeline's own share of a frame: its cursor alone, then the 3D view alone.
    duration = app.doc.plan.trajectory.duration
    for name, fn in (("timeline cursor alone (set_time + Tk repaint)", tp.set_time),
                     ("3D view frame alone (overlays off)", view.show_frame)):
        out = []
        for t in np.linspace(0.0, duration, 300):
            t0 = time.perf_counter()
            fn(float(t))
            app.root.update_idletasks()
            out.append(time.perf_counter() - t0)
        rows.append((f"{name}: median / p95", f"{percentile(out, 50):.2f} / {percentile(out, 95):.2f} ms", ""))
    return rows


def frame_rows(app, profile: int = 0, example: str = "walk", robot: str | None = None) -> list[tuple]:
    """``--frames``: the example (walk; ``--example stairs``: on terrain) solved twice (the
    first plan is the ghost), then ``panel_configurations`` and the canvas items restacked
    per frame; with ``profile``, that many frames with the timeline shown and every overlay
    on under cProfile (printed, top 25 by own time). With ``robot`` (a library id),
    ``robot_trot`` of it instead of the example: legs with knees."""
    from quadruped_gui.files.scenario import load_scenario
    from quadruped_gui.gui.logic import AppState
    from quadruped_gui.scene.scene3d import OVERLAYS

    solve_in_app(app, robot_trot(robot, 1.2) if robot else load_scenario(ROOT / "examples" / f"{example}.json"))
    assert app.start_solve()
    run_until(app.root, lambda: app.state is AppState.DONE, 120)
    app.timeline_panel.bg.wait(60)
    rows = panel_configurations(app)
    cv = app.view.canvas3d
    raises, n = cv.raises, 300
    frame_times(app, n)
    items = sum(1 for k in cv._items if k[0] == "feature")
    rows.append((f"{example}: items restacked per frame (terrain items drawn)", f"{(cv.raises - raises) / n:.2f} ({items})",
                 ""))
    if profile:
        import cProfile
        import pstats

        app.lower.select(1)
        for name in OVERLAYS:
            app.view.overlay_vars[name].set(True)
        app.view.overlays_changed()
        run_until(app.root, lambda: False, 0.5)
        prof = cProfile.Profile()
        prof.enable()
        frame_times(app, profile)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    return rows


LIVE_STAGES = (
    ("debounce", "commit → the live solve's START (debounce)"),
    ("start", "START: fields, gait and reach checks, warm start, sent to the solver"),
    ("solver", "solver (its own solve_seconds)"),
    ("transfer", "the solver's other time, the transfer back, the 40 ms poll"),
    ("accept", "result accepted: trajectory, plan listeners (view, grid, timeline, report)"),
    ("idle", "Tk's redraw at idle time (3D canvas, timeline figure)"),
    ("total", "commit → first frame of the new plan drawn"),
)


def live_edits(app, example: Path):
    """The example's two live edits, each committed then timed to the new plan's first
    frame: a goal drag (Shift + left drag in the 3D view, 0.1 m, released) and a grid
    cell clicked (the first leg's second slot). Yields (edit, stage → seconds, listener
    name → seconds)."""
    from quadruped_gui.gui.logic import AppState

    app.open_path(str(example))
    assert solve_in_app(app, app.doc.scenario())
    app.replay_bar.loop_var.set(True)
    app.solve_panel.live.set(True)
    app.replay_bar.play(from_start=True)  # the previous plan plays meanwhile
    panel, doc, root = app.solve_panel, app.doc, app.root
    marks: dict[str, float] = {}
    listeners: dict[str, float] = {}
    start, handle = panel.start, panel.handle

    def timed_start():
        marks.setdefault("start0", time.perf_counter())
        ok = start()
        marks.setdefault("start1", time.perf_counter())
        return ok

    def timed_handle(msg):
        if msg[0] != "done":
            return handle(msg)
        marks["done"] = time.perf_counter()
        marks["solver"] = float(msg[1].get("solve_seconds", 0.0))
        handle(msg)
        marks["accepted"] = time.perf_counter()
        root.after_idle(lambda: marks.setdefault("drawn", time.perf_counter()))

    def wrap(fn):
        name = getattr(fn, "__qualname__", repr(fn))

        def timed(changes):
            t0 = time.perf_counter()
            fn(changes)
            if "done" in marks and "accepted" not in marks:
                listeners[name] = listeners.get(name, 0.0) + time.perf_counter() - t0
        return timed

    saved = list(doc._listeners)
    doc._listeners[:] = [wrap(fn) for fn in saved]
    panel.start, panel.handle = timed_start, timed_handle
    try:
        for edit in ("goal drag", "cell click"):
            marks.clear()
            listeners.clear()
            run_until(root, lambda: False, 0.3)
            if edit == "goal drag":
                c = app.view.canvas3d.canvas
                x, y = c.winfo_width() // 2, c.winfo_height() // 2
                c.event_generate("<ButtonPress-1>", x=x, y=y, state=0x1)
                for i in range(1, 6):
                    c.event_generate("<B1-Motion>", x=x + 4 * i, y=y, state=0x101)
                    root.update()
                    time.sleep(0.02)
                marks["commit"] = time.perf_counter()
                c.event_generate("<ButtonRelease-1>", x=x + 20, y=y, state=0x101)
            else:
                gp = app.grid_panel
                cx, cy = gp.cell_centre(0, 1)
                marks["commit"] = time.perf_counter()
                gp.canvas.event_generate("<ButtonPress-1>", x=int(cx), y=int(cy))
                gp.canvas.event_generate("<ButtonRelease-1>", x=int(cx), y=int(cy))
            ok = run_until(root, lambda: "drawn" in marks and app.state is AppState.DONE, 120)
            if not ok or not doc.plan_current:
                raise RuntimeError(f"{example.name} {edit}: no current plan ({app.outcome})")
            st = {"debounce": marks["start0"] - marks["commit"], "start": marks["start1"] - marks["start0"],
                  "solver": marks["solver"], "transfer": marks["done"] - marks["start1"] - marks["solver"],
                  "accept": marks["accepted"] - marks["done"], "idle": marks["drawn"] - marks["accepted"],
                  "total": marks["drawn"] - marks["commit"]}
            yield edit, st, dict(listeners)
    finally:
        doc._listeners[:] = saved
        panel.start, panel.handle = start, handle
        app.solve_panel.live.set(False)
        app.replay_bar.pause()


def live_rows(app, examples) -> list[tuple]:
    """Medians over the examples' goal drags and cell edits of each stage (``LIVE_STAGES``)."""
    runs, per_listener, lines = [], {}, []
    for ex in examples:
        for edit, st, ls in live_edits(app, ex):
            runs.append(st)
            for k, v in ls.items():
                per_listener.setdefault(k, []).append(v)
            lines.append((f"  {ex.stem}, {edit}: total / solver", f"{st['total'] * 1000:.0f} / "
                          f"{st['solver'] * 1000:.0f} ms", f"over by {(st['total'] - st['solver']) * 1000:.0f} ms"))
    rows = []
    for key, label in LIVE_STAGES:
        rows.append((f"live edit: {label}", f"{statistics.median(r[key] for r in runs) * 1000:.0f} ms",
                     f"median of {len(runs)}"))
    over = statistics.median(r["total"] - r["solver"] for r in runs)
    rows.append(("live edit: total − solver", f"{over * 1000:.0f} ms", "≤ 500 ms"))
    for name, v in sorted(per_listener.items(), key=lambda kv: -statistics.median(kv[1]))[:6]:
        rows.append((f"  accept: {name}", f"{statistics.median(v) * 1000:.1f} ms", "median"))
    return rows + lines


def terrain_shots(app, shot, sw: int, sh: int) -> None:
    """terrain-stairs- and terrain-gap-WxH.png: the example solved, mid-replay, with the
    Terrain tab and the timeline's height strip (the ground under the CoM); then
    footholds-stairs- and footholds-gap-WxH.png: the footholds overlay in the top camera,
    the gait grid's badges of the features stood on."""
    from quadruped_gui.gui.background import plan_validated
    from quadruped_gui.gui.logic import AppState
    from quadruped_gui.scene.sampler import plan_footholds

    for name, at in (("stairs", 0.55), ("gap", 0.45)):
        app.load(app.doc.scenario(), None)  # not modified: opening asks nothing
        app.open_path(str(ROOT / "examples" / f"{name}.json"))
        app.start_solve()
        run_until(app.root, lambda: app.state is AppState.DONE, 300)
        app.side.select(app.side_tabs["Terrain"])
        app.lower.select(1)  # the Timeline tab, its height strip: the ground under the CoM
        app.timeline_panel.set_strips(["height", "force"])
        app.timeline_panel.bg.wait(60)
        run_until(app.root, lambda: False, 0.5)
        app.view.fit()  # the robot, its path and the terrain; then closer, about the robot
        app.replay_bar.seek(app.doc.plan.trajectory.duration * at)
        cv = app.view.canvas3d
        robot = cv.screen_of(cv.robots[0].position)
        cv.set_view(cv.view.zoomed(3, at=robot, size=cv._canvas_size()))
        app.replay_bar.seek(app.doc.plan.trajectory.duration * at)
        run_until(app.root, lambda: False, 0.5)
        shot(f"terrain-{name}")
        # The footholds overlay in the top camera, framed on the plan; the gait grid's badges.
        app.lower.select(0)
        app.view.set_overlay("footholds", True)
        cv.fit("top")
        feet = np.array([f.position for f in plan_footholds(plan_validated(app.doc.plan))[0]])
        middle = cv.screen_of((feet.min(axis=0) + feet.max(axis=0)) / 2.0)
        cv.set_view(cv.view.zoomed(4, at=middle, size=cv._canvas_size()))  # four wheel notches over the feet
        app.replay_bar.seek(app.doc.plan.trajectory.duration * 0.1)  # the robot near its start, off the features
        run_until(app.root, lambda: False, 0.5)
        shot(f"footholds-{name}")
        app.view.set_overlay("footholds", False)


def screenshots(out: Path, sizes=((1366, 768), (1024, 640), (1920, 1080)), only: str | None = None) -> None:  # only: "terrain" or "robots"
    """For each screen size: idle-WxH.png (a new window), grid-WxH.png (a painted grid,
    a goal being typed), replay-WxH.png (mid-replay), overlays-WxH.png (overlays, the
    timeline, the report), unconverged-WxH.png (a solve stopped early, viewed anyway),
    and at 1366 × 768 failure- (a solve stopped early, not viewed: its mark on the grid)
    and reach- (a start height out of the legs' reach), at 1366 × 768 and 1024 × 640
    terrain-stairs- and terrain-gap- (``terrain_shots``; ``only="terrain"``: just those),
    each of the whole screen with the window opened at the size it takes on that screen."""
    import tkinter as tk

    from quadruped_gui.app import App
    from quadruped_gui.gui.logic import AppState
    from quadruped_gui.app import window_size
    from xdisplay import VirtualDisplay, screenshot

    out.mkdir(parents=True, exist_ok=True)
    # A fresh settings folder: each size opens with its default layout (not the user's,
    # nor the one the previous size left), and the user's settings stay untouched.
    import tempfile
    settings = Path(tempfile.mkdtemp(prefix="quadruped-gui-shots-"))
    os.environ["QUADRUPED_GUI_CONFIG_DIR"] = str(settings / "config")
    os.environ["QUADRUPED_GUI_STATE_DIR"] = str(settings / "state")
    for sw, sh in sizes:
        vd = VirtualDisplay(sw, sh)
        vd.start()
        try:
            root = tk.Tk()
            w, h = window_size(sw, sh)
            root.geometry(f"{w}x{h}+0+0")
            app = App(root, worker_kind="process")
            tag = f"{sw}x{sh}"

            def shot(name):
                # The pointer rests off the window, so no tooltip covers the picture.
                subprocess.run(["xdotool", "mousemove", str(sw - 2), str(sh - 2)], check=False)
                root.update()
                time.sleep(0.3)
                root.update()
                path = out / f"{name}-{tag}.png"
                screenshot(str(path))
                print("wrote", path)

            run_until(root, lambda: False, 1.0)
            if only in ("terrain", "robots", "solver"):
                {"terrain": lambda: terrain_shots(app, shot, sw, sh), "robots": lambda: robot_screenshots(app, shot),
                 "solver": lambda: solver_screenshot(app, shot)}[only]()
                app.close()
                continue
            shot("idle")
            app.open_path(str(ROOT / "examples" / "trot_run.json"))
            gp = app.grid_panel
            root.update()
            # Paint by right-button drags: swing down LF's second slot, contact back on LH.
            c = gp.canvas
            gp.toggle_paint_mode()
            for (a, b) in (((0, 1), (3, 1)),):
                x0, y0 = gp.cell_centre(*a)
                x1, y1 = gp.cell_centre(*b)
                c.event_generate("<ButtonPress-3>", x=int(x0), y=int(y0))
                c.event_generate("<Motion>", x=int(x1), y=int(y1), state=0x400)
                c.event_generate("<ButtonRelease-3>", x=int(x1), y=int(y1), state=0x400)
            gp.toggle_paint_mode()
            x0, y0 = gp.cell_centre(1, 1)
            c.event_generate("<ButtonPress-3>", x=int(x0), y=int(y0))
            c.event_generate("<ButtonRelease-3>", x=int(x0), y=int(y0), state=0x400)
            x0, y0 = gp.cell_centre(2, 5)
            c.event_generate("<Motion>", x=int(x0), y=int(y0))  # the hover readout
            field = app.motion_form.fields["final.ez"]
            field.var.set("-60")  # a typed value: the goal preview turns at once
            shot("grid")
            field.set(field.committed)
            app.load(app.doc.scenario(), None)
            app.open_path(str(ROOT / "examples" / "trot_run.json"))
            app.start_solve()
            run_until(root, lambda: app.state is AppState.DONE, 120)
            app.replay_bar.seek(app.doc.plan.trajectory.duration * 0.42)
            app.view.fit()
            app.replay_bar.seek(app.doc.plan.trajectory.duration * 0.42)
            gp.hover_var.set("")
            shot("replay")
            # The plan's panels: overlays on, the timeline's values under the pointer, the
            # solve report scrolled into view.
            for name in ("forces", "pyramids", "support", "com", "swing"):
                app.view.overlay_vars[name].set(True)
            app.view.overlays_changed()
            tp = app.timeline_panel
            if sh >= 1000:
                tp.set_strips(["force", "friction", "height", "angles"])
            app.timeline_panel.bg.wait(60)
            app.report_panel.bg.wait(60)
            run_until(root, lambda: False, 0.5)
            t_shot = app.doc.plan.trajectory.duration * 0.42
            app.replay_bar.seek(t_shot)
            ax = next(iter(tp.timeline.axes.values()))
            bb = ax.get_window_extent()
            x = ax.transData.transform((t_shot + 0.01, 0.0))[0]
            tp.widget.event_generate("<Motion>", x=int(x), y=int(tp.figure.bbox.height - (bb.y0 + bb.y1) / 2))
            app.side.select(app.report_panel.frame)
            app.lower.select(1)  # the Timeline tab
            run_until(root, lambda: False, 0.5)
            shot("overlays")
            # A solve stopped after 5 iterations, viewed anyway: marked as not converged.
            for name in ("forces", "pyramids", "support", "com", "swing"):
                app.view.overlay_vars[name].set(False)
            app.view.overlays_changed()
            app.doc.set_setting("max_iter", 5)
            app.solve_panel.cold_var.set(True)  # warm from the plan it would converge at once
            app.start_solve()
            run_until(root, lambda: app.state is AppState.DONE, 120)
            app.report_panel.view_attempt()
            app.timeline_panel.bg.wait(60)
            app.report_panel.bg.wait(60)
            app.replay_bar.seek(1.0)
            app.side.select(app.report_panel.frame)
            tp.hover_var.set("")
            shot("unconverged")
            if (sw, sh) == (1366, 768):
                # A solve stopped after 3 iterations, not viewed: where it failed, in the
                # outcome and on the grid.
                app.load(app.doc.scenario(), None)
                app.doc.set_setting("max_iter", 3)
                app.start_solve()
                run_until(root, lambda: app.state is AppState.DONE, 120)
                app.lower.select(0)  # the Gait grid tab
                app.side.select(0)
                shot("failure")
                # A start height the legs cannot reach: the message under the pose fields.
                app.load(app.doc.scenario(), None)
                field = app.motion_form.fields["initial.pz"]
                field.var.set("1.5")
                field.commit()
                shot("reach")
            if (sw, sh) in ((1366, 768), (1024, 640)):
                terrain_shots(app, shot, sw, sh)
                app.load(app.doc.scenario(), None)
                robot_screenshots(app, shot)
            app.close()
        finally:
            vd.stop()


def robot_trot(robot_id: str, length: float):
    """examples/trot_run.json for a library robot: three trot cycles along +x over
    ``length`` m, the start and the goal at the robot's stand height."""
    import json

    from quadruped_gui.files.scenario import scenario_from_dict
    from quadruped_gui.model.robot import library_robot

    d = json.loads((ROOT / "examples" / "trot_run.json").read_text())
    h = round(library_robot(robot_id).stand_height, 3)
    d.update(name=f"{robot_id}_trot", model={"robot": robot_id}, presets=["trot", "trot", "trot"])
    d["description"] = f"trot_run's timing, trotting {length:g} m on a {robot_id}"
    d["initial"] = {"position": [1.0, 1.5, h], "euler_zyx_deg": [0, 0, 0]}
    d["final"] = {"position": [1.0 + length, 1.5, h], "euler_zyx_deg": [0, 0, 0]}
    return scenario_from_dict(d)


def leg_rows(app, rounds: int = 3, frames: int = 200) -> list[tuple]:
    """``--legs``: the 3D view's own frame (``Canvas3D.draw``) and the scene it draws
    (``robot_scene``), the seed's walk against a Go2 and an ANYmal C trot (legs with knees
    by inverse kinematics), interleaved in rounds so that the machine's load falls on all."""
    from quadruped_gui.files.scenario import load_scenario
    from quadruped_gui.scene.scene3d import robot_scene

    root, plans = app.root, {}
    for name, sc in (("seed, walk example", load_scenario(ROOT / "examples" / "walk.json")),
                     ("unitree_go2, robot_trot 1.2 m", robot_trot("unitree_go2", 1.2)),
                     ("anymal_c, robot_trot 2.0 m", robot_trot("anymal_c", 2.0))):
        solve_in_app(app, sc)
        run_until(root, lambda: app.doc.plan is not None, 30)
        plans[name] = (app.doc.scenario(), app.doc.plan.result)
    draw = {n: [] for n in plans}
    scene = {n: [] for n in plans}
    cv = app.view.canvas3d
    for _ in range(rounds):
        for n, (sc, result) in plans.items():
            app.load(sc, None)
            app.doc.set_plan(result, app.doc.portable_dict())
            run_until(root, lambda: False, 0.3)
            tr = app.doc.plan.trajectory
            for t in np.linspace(0.0, tr.duration, frames):
                app.view.show_frame(float(t))
                root.update_idletasks()
                draw[n].append(cv.frame_times[-1])
            model, robot = app.doc.model, cv.robots[0]
            t0 = time.perf_counter()
            for _ in range(300):
                robot_scene(model, [robot], True, True, cv.path)
            scene[n].append((time.perf_counter() - t0) / 300)
    rows = []
    for n in plans:
        rows.append((f"{n}: 3D frame (Canvas3D.draw) median / p95",
                     f"{percentile(draw[n], 50):.2f} / {percentile(draw[n], 95):.2f} ms", "< 5 ms median"))
        rows.append((f"{n}: robot_scene, best round", f"{1e3 * min(scene[n]):.2f} ms", ""))
    return rows


def solver_screenshot(app, shot) -> None:
    """solver-: the go2_trot example (joint limits on) opened, the Solver tab in view."""
    app.open_path(str(ROOT / "examples" / "go2_trot.json"))
    app.side.select(app.side_tabs["Solver"])
    run_until(app.root, lambda: False, 0.5)
    shot("solver")


def robot_screenshots(app, shot) -> None:
    """robot-select-: trot_run opened, ANYmal C chosen in the Robot tab (the offer to stand
    the start and goal at its height); robot-go2- and robot-anymal-: each robot's trot solved
    and replayed mid-way, the Robot tab with the legs unfolded."""
    from quadruped_gui.gui.logic import AppState

    root, mf = app.root, app.model_form
    app.open_path(str(ROOT / "examples" / "trot_run.json"))
    app.side.select(app.side_tabs["Robot"])
    mf.choose("anymal_c")
    run_until(root, lambda: False, 0.5)
    shot("robot-select")
    for name, robot_id, length, leg in (("robot-go2", "unitree_go2", 1.2, "LF"),
                                        ("robot-anymal", "anymal_c", 2.0, "LH")):
        app.load(robot_trot(robot_id, length), None)
        app.start_solve()
        run_until(root, lambda: app.state is AppState.DONE, 120)
        app.side.select(app.side_tabs["Robot"])
        if not mf.legs_open.get():
            mf.legs_button.invoke()
        mf.leg_var.set(leg)
        mf._show_leg()
        app.view.fit()
        app.replay_bar.seek(app.doc.plan.trajectory.duration * 0.4)
        app.lower.select(0)
        run_until(root, lambda: False, 0.5)
        app.side_scrolls["Robot"].see(mf.legs_frame)
        shot(name)


def print_rows(rows) -> None:
    w = max(len(r[0]) for r in rows)
    print(f"{'measure':<{w}}  {'value':<26}  target / note")
    print("-" * (w + 50))
    for name, value, note in rows:
        print(f"{name:<{w}}  {value:<26}  {note}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-long", action="store_true", help="skip the 20 s trot (latency, cancel)")
    ap.add_argument("--thread", type=float, default=0.0, metavar="S",
                    help="also measure a worker thread for S seconds of the long solve")
    ap.add_argument("--screenshots", metavar="DIR", help="only take the screenshots, into DIR")
    ap.add_argument("--size", metavar="WxH", help="with --screenshots: only this screen size")
    ap.add_argument("--only", choices=["terrain", "robots", "solver"],
                    help="with --screenshots: only these (terrain-stairs, terrain-gap; the robots'; or the Solver "
                         "tab's, at 1366x768, 1024x640)")
    ap.add_argument("--robot", metavar="ID", help="with --frames: a trot of this library robot instead of the example")
    ap.add_argument("--legs", action="store_true",
                    help="only: the 3D frame of the seed against robots with knees, interleaved")
    ap.add_argument("--startup", nargs="*", metavar="TREE",
                    help="only: start-up to a usable window, median of 5; with TREEs, this tree and each "
                         "of those (other checkouts) interleaved, and the ratios")
    ap.add_argument("--runs", type=int, default=5, help="with --startup: runs of each tree (default 5)")
    ap.add_argument("--live", action="store_true",
                    help="only: live edits (the examples' goal drags and cell clicks) to the new plan's first "
                         "frame, the stages' medians")
    ap.add_argument("--frames", action="store_true",
                    help="only: frame draw (walk example) with the timeline hidden / shown and the overlays "
                         "off / on, the replay's fps")
    ap.add_argument("--example", default="walk", metavar="NAME",
                    help="with --frames: the example to replay (default walk; stairs: on terrain)")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="with --frames: also profile N frames with the timeline shown and the overlays on "
                         "(cProfile, the top 25 by own time)")
    ap.add_argument("--cancel-check", action="store_true",
                    help="only: Cancel a 1001-knot solve, the plan check in a process vs a thread")
    args = ap.parse_args(argv)
    # The window remembers recent files; keep the benchmark's out of the user's list.
    os.environ.setdefault("QUADRUPED_GUI_CONFIG_DIR", tempfile.mkdtemp(prefix="bench-gui-config-"))

    from xdisplay import VirtualDisplay, display_usable

    if args.screenshots:  # each size on a virtual screen of its own, in a process of its own
        if args.size:
            screenshots(Path(args.screenshots), [tuple(int(v) for v in args.size.split("x"))], only=args.only)
            return 0
        sizes = ("1366x768", "1024x640") if args.only else ("1366x768", "1024x640", "1920x1080")
        for size in sizes:
            subprocess.run([sys.executable, __file__, "--screenshots", args.screenshots, "--size", size]
                           + (["--only", args.only] if args.only else []), check=True)
        return 0
    vd = None
    if not display_usable()[0]:
        vd = VirtualDisplay(1600, 1000)
        vd.start()
    try:
        import tkinter as tk

        from quadruped_gui.app import App
        from quadruped_gui.files.scenario import load_scenario

        rows = []
        if args.startup is not None:
            trees = [ROOT] + [Path(t).resolve() for t in args.startup]
            print_rows(startup_rows(measure_startup(trees, args.runs)))
            return 0
        if args.live:
            root = tk.Tk()
            root.geometry("1346x678+0+0")
            app = App(root, worker_kind="process")
            root.update()
            run_until(root, lambda: False, 1.5)  # the solver child starts
            examples = sorted(p for p in (ROOT / "examples").glob("*.json"))
            print_rows(live_rows(app, examples))
            app.close()
            return 0
        if args.frames:
            root = tk.Tk()
            root.geometry("1346x678+0+0")
            app = App(root, worker_kind="process")
            root.update()
            run_until(root, lambda: False, 1.5)
            print_rows(frame_rows(app, args.profile, args.example, args.robot))
            app.close()
            return 0
        if args.legs:
            root = tk.Tk()
            root.geometry("1346x678+0+0")
            app = App(root, worker_kind="process")
            root.update()
            run_until(root, lambda: False, 1.5)
            print_rows(leg_rows(app))
            app.close()
            return 0
        if args.cancel_check:
            root = tk.Tk()
            root.geometry("1560x960+0+0")
            app = App(root, worker_kind="process")
            root.update()
            run_until(root, lambda: False, 1.5)
            rows += cancel_then_check(app)
            app.close()
            print_rows(rows)
            return 0
        rows += startup_rows(measure_startup())

        root = tk.Tk()
        root.geometry("1560x960+0+0")
        app = App(root, worker_kind="process")
        root.update()
        run_until(root, lambda: False, 1.5)  # let the solver child start
        jump = load_scenario(ROOT / "examples" / "walk.json")
        t0 = time.perf_counter()
        solve_in_app(app, jump)
        rows.append(("small solve through the GUI (walk example)", f"{time.perf_counter() - t0:.2f} s",
                     app.outcome[:40]))
        ft = frame_times(app)
        rows.append(("frame draw (robot + axes + terrain), median", f"{percentile(ft, 50):.2f} ms", "< 5 ms"))
        rows.append(("frame draw, p95", f"{percentile(ft, 95):.2f} ms", ""))
        fps, err, wall, expected = replay_timing(app, "normal")
        rows.append(("replay at 1×: frames per second", f"{fps:.0f} fps", "≥ 30 fps"))
        rows.append((f"replay at 1×: real-time error ({expected:.1f} s motion)",
                     f"{100 * err:+.2f} % ({wall:.3f} s)", "within 2 %"))
        fps5, err5, wall5, exp5 = replay_timing(app, "very fast")
        rows.append(("replay at 5×: fps / real-time error", f"{fps5:.0f} fps / {100 * err5:+.2f} %", ""))
        from quadruped_gui.gui.logic import AppState
        assert app.start_solve()  # a second solve of it: the first plan is the ghost
        run_until(app.root, lambda: app.state is AppState.DONE, 120)
        assert app.doc.previous_plan is not None
        app.timeline_panel.bg.wait(60)
        rows += panel_configurations(app)

        if not args.no_long:
            late, secs, outcome, _ = long_solve_latency(app)
            rows.append(("long solve (20 s trot, dt 0.01, K = 2001), process worker",
                         f"{secs:.1f} s", outcome[:48]))
            rows.append(("  Tk latency p50 / p99 / max during it",
                         f"{percentile(late, 50):.1f} / {percentile(late, 99):.1f} / "
                         f"{percentile(late, 100):.1f} ms", "p99 < 50 ms"))
            rows.append(("  latency samples", f"{len(late)}", ""))
            c, outcome = cancel_latency(app)
            rows.append(("Cancel → idle (long solve, after 3 iterations)", f"{c * 1000:.0f} ms",
                         f"< 1 s; {outcome[:38]}"))
        app.close()

        if args.thread and not args.no_long:
            root = tk.Tk()
            root.geometry("1560x960+0+0")
            app = App(root, worker_kind="thread")
            root.update()
            late, secs, outcome, cancel = long_solve_latency(app, args.thread)
            rows.append((f"thread worker, first {args.thread:g} s of the long solve: Tk latency p50 / p99 / max",
                         f"{percentile(late, 50):.1f} / {percentile(late, 99):.1f} / "
                         f"{percentile(late, 100):.1f} ms", "(why a process)"))
            rows.append(("thread worker: Cancel → idle", f"{cancel * 1000:.0f} ms", ""))
            app.close()

        print_rows(rows)
        print(f"\nmachine: {os.cpu_count()} cores, Python {sys.version.split()[0]}, "
              f"display {os.environ.get('DISPLAY')}{' (Xvfb started here)' if vd else ''}")
    finally:
        if vd is not None:
            vd.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
