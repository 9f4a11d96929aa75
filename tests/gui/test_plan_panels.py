"""The panels that show what a plan asks of the robot: the timeline, the 3D overlays,
the solve report, and the File menu's exports, on a real X display."""

from __future__ import annotations

import csv
import io
import re

import numpy as np
import pytest

tk = pytest.importorskip("tkinter")

from PIL import Image  # noqa: E402

from plans import raw, stepped_plan  # noqa: E402
from quadruped_gui.verify.check import check_result  # noqa: E402
from quadruped_gui.outputs.export import CSV_COLUMNS  # noqa: E402
from quadruped_gui.gui.report_panel import EMPTY_TEXT as REPORT_EMPTY  # noqa: E402
from quadruped_gui.gui.timeline_panel import EMPTY_TEXT, STALE_FACE, UNCONVERGED_FACE  # noqa: E402
from quadruped_gui.outputs.report import NOT_CONVERGED_MARK  # noqa: E402
from quadruped_gui.scene.scene3d import OVERLAYS  # noqa: E402
from quadruped_gui.outputs.timeline import STRIPS  # noqa: E402
from test_window import pump, running_app, type_in  # noqa: E402

OVERLAY_KEYS = {"forces": "force", "pyramids": "pyramid", "support": "support", "com": "com",
                "swing": "swing", "footholds": "foothold", "ghost": "ghost"}


@pytest.fixture
def app():
    with running_app("thread") as a:
        yield a


def open_plan(app, result=None, path="stepped.result.json"):
    """Open a result (a 1 s stepped trot) as if from a file, and wait for the background
    check (timeline's fidelity, the report)."""
    d = result if result is not None else stepped_plan()
    app.lower.select(app.timeline_panel.frame)  # the Timeline tab, as a user looking at it
    app.doc.open_result(raw(d), path)
    settle(app)
    return d


def settle(app):
    for bg in (app.timeline_panel.bg, app.report_panel.bg, app.exports.bg):
        assert bg.wait(120), "a background job did not finish"
    pump(app.root, 0.2)


def hover_time(text):
    m = re.match(r"t (\d+\.\d+) s \(step \d+\)", text)
    assert m, text
    return float(m.group(1))


def cursor_time(panel):
    tl = panel.timeline
    line = tl._cursors[0]
    return float(line.get_xdata()[0]) if line.get_visible() else None


def widget_xy(panel, t, strip=None):
    """Tk widget coordinates (px) of time ``t`` in the middle of a strip (the figure
    fills the widget pixel for pixel; its y axis points up)."""
    tl = panel.timeline
    ax = tl.axes[strip] if strip else next(iter(tl.axes.values()))
    x_fig = ax.transData.transform((t, 0.0))[0]
    bb = ax.get_window_extent()
    y_fig = (bb.y0 + bb.y1) / 2.0
    assert panel.figure.bbox.width == pytest.approx(panel.widget.winfo_width(), abs=1)
    return int(round(x_fig)), int(round(panel.figure.bbox.height - y_fig))


# The timeline ----------------------------------------------------------------------------

def test_without_a_plan_the_timeline_says_what_it_will_show(app):
    texts = [t.get_text() for t in app.timeline_panel.figure.texts]
    assert texts == [EMPTY_TEXT]
    open_plan(app)
    assert not app.timeline_panel.figure.texts and app.timeline_panel.timeline is not None
    app.new_scenario()
    assert [t.get_text() for t in app.timeline_panel.figure.texts] == [EMPTY_TEXT]
    assert app.report_panel.text() == REPORT_EMPTY


def test_the_timeline_cursor_follows_the_replay_by_blitting(app):
    open_plan(app)
    panel, rb = app.timeline_panel, app.replay_bar
    assert panel.timeline is not None and panel.timeline.strips == panel.strips
    rb.seek(0.4)
    assert cursor_time(panel) == pytest.approx(0.4)
    pump(app.root, 0.3)  # any pending full draw happens now
    draws = panel.full_draws
    for t in np.linspace(0.0, 1.0, 15):
        rb.seek(float(t))
        app.root.update()
        assert cursor_time(panel) == pytest.approx(t)
    assert panel.full_draws == draws  # replay frames move only the cursor
    blits = panel.blits
    rb.seek(0.5)
    rb.seek(0.5 + 1e-5)  # the same pixel column: nothing to draw
    assert panel.blits == blits + 1 and cursor_time(panel) == pytest.approx(0.5 + 1e-5)
    rb.set_speed("very fast")
    rb.play(from_start=True)
    assert pump(app.root, until=lambda: not rb.playing, timeout=20)
    assert cursor_time(panel) == pytest.approx(1.0)
    rb.stop()
    assert cursor_time(panel) is None  # back to the preview: no cursor


def test_a_click_and_a_drag_on_the_timeline_scrub_the_replay_and_hover_shows_values(app):
    open_plan(app)
    panel, rb = app.timeline_panel, app.replay_bar
    pump(app.root, 0.3)
    w = panel.widget
    x, y = widget_xy(panel, 0.6)
    w.event_generate("<Motion>", x=x, y=y)
    pump(app.root, 0.05)
    text = panel.hover_text()
    assert hover_time(text) == pytest.approx(0.6, abs=0.01) and "f_z LF" in text and " N" in text
    w.event_generate("<ButtonPress-1>", x=x, y=y)
    pump(app.root, 0.05)
    assert rb.clock.time() == pytest.approx(0.6, abs=0.02)
    assert cursor_time(panel) == pytest.approx(rb.clock.time())
    x2, y2 = widget_xy(panel, 0.85)
    w.event_generate("<B1-Motion>", x=x2, y=y2, state=0x100)
    w.event_generate("<Motion>", x=x2, y=y2, state=0x100)
    pump(app.root, 0.05)
    assert rb.clock.time() == pytest.approx(0.85, abs=0.02)
    w.event_generate("<ButtonRelease-1>", x=x2, y=y2, state=0x100)
    x3, y3 = widget_xy(panel, 0.2)
    w.event_generate("<Motion>", x=x3, y=y3)  # no button: hover only, no scrubbing
    pump(app.root, 0.05)
    assert rb.clock.time() == pytest.approx(0.85, abs=0.02)
    assert hover_time(panel.hover_text()) == pytest.approx(0.2, abs=0.01)


def test_strips_are_shown_and_hidden_from_the_menu(app):
    open_plan(app)
    panel = app.timeline_panel
    menu = panel.strips_menu
    labels = [menu.entrycget(i, "label") for i in range(menu.index("end") + 1)]
    assert labels == list(STRIPS.values())
    draws = panel.full_draws
    menu.invoke(labels.index(STRIPS["fidelity"]))
    menu.invoke(labels.index(STRIPS["height"]))
    pump(app.root, 0.3)
    assert set(panel.timeline.axes) == {"force", "friction", "height", "fidelity"}
    assert panel.full_draws > draws  # a strip change redraws the figure
    menu.invoke(labels.index(STRIPS["force"]))
    assert "force" not in panel.timeline.axes
    for name in ("friction", "height"):
        panel.strip_vars[name].set(False)
        panel._strip_toggled(name)
    menu.invoke(labels.index(STRIPS["fidelity"]))  # the last one stays
    assert panel.strips == ("fidelity",) and tuple(panel.timeline.axes) == ("fidelity",)


def test_the_fidelity_strip_waits_for_the_background_check(app):
    panel = app.timeline_panel
    panel.set_strips(["force", "fidelity"])
    app.doc.open_result(raw(stepped_plan()), "s.result.json")
    if not panel.fidelity_ready:  # the check runs off the Tk thread: the strip comes later
        assert "fidelity" not in panel.timeline.axes
        assert "computing the fidelity" in panel.status_var.get()
    settle(app)
    assert panel.fidelity_ready and "fidelity" in panel.timeline.axes
    assert "computing" not in panel.status_var.get()


def test_an_out_of_date_plan_is_greyed_and_one_that_did_not_converge_is_marked(app):
    open_plan(app)
    panel = app.timeline_panel
    assert panel.status_var.get() == ""
    type_in(app.motion_form.fields["final.px"], "1.7")
    pump(app.root, 0.2)
    assert "out of date" in panel.status_var.get()
    assert all(ax.get_facecolor()[:3] == pytest.approx(tuple(int(STALE_FACE[i:i + 2], 16) / 255 for i in (1, 3, 5)))
               for ax in panel.timeline.axes.values())
    assert "out of date" in app.report_panel.title_var.get()
    app.undo()
    pump(app.root, 0.2)
    assert panel.status_var.get() == ""
    open_plan(app, stepped_plan(status="max_iter"))
    assert NOT_CONVERGED_MARK in panel.status_var.get()
    face = tuple(int(UNCONVERGED_FACE[i:i + 2], 16) / 255 for i in (1, 3, 5))
    assert panel.timeline.axes["force"].get_facecolor()[:3] == pytest.approx(face)


def test_the_timeline_tab_shares_the_room_under_the_3d_view_with_the_grid(app):
    open_plan(app)
    panel = app.timeline_panel
    app.lower.select(0)
    pump(app.root, 0.2)
    assert app.grid_panel.canvas.winfo_ismapped() and not panel.widget.winfo_ismapped()
    app.replay_bar.seek(0.5)  # a frame with the timeline hidden still moves its cursor
    app.lower.select(1)
    pump(app.root, 0.3)
    assert panel.widget.winfo_ismapped() and cursor_time(panel) == pytest.approx(0.5)


# 3D overlays -----------------------------------------------------------------------------

def overlay_items(app, kind):
    cv = app.view.canvas3d
    return [item for key, item in cv._items.items() if key[:2] == ("overlay", kind)]


@pytest.mark.parametrize("name", [o for o in OVERLAYS if o != "ghost"])
def test_an_overlay_toggle_adds_and_removes_its_canvas_items(app, name):
    open_plan(app)
    app.replay_bar.seek(0.3)  # feet in contact and in swing (a trot)
    v, cv = app.view, app.view.canvas3d
    n0 = len(cv.canvas.find_all())
    assert not overlay_items(app, OVERLAY_KEYS[name])
    v.set_overlay(name, True)
    items = overlay_items(app, OVERLAY_KEYS[name])
    assert items and all(cv.canvas.type(i) for i in items)
    assert len(cv.canvas.find_all()) > n0
    if name == "forces":  # the scale is shown
        assert "body weight" in cv.canvas.itemcget(cv._legend_item, "text")
    app.replay_bar.seek(0.7)  # they follow the replay
    assert overlay_items(app, OVERLAY_KEYS[name])
    v.set_overlay(name, False)
    assert not overlay_items(app, OVERLAY_KEYS[name])
    assert not any(cv.canvas.type(i) for i in items)  # deleted from the canvas
    assert len(cv.canvas.find_all()) == n0


def test_the_menu_entries_toggle_overlays_and_the_ghost_shows_the_previous_plan(app):
    first = open_plan(app)
    doc = app.doc
    app.replay_bar.seek(0.5)
    v = app.view
    labels = [v.overlay_menu.entrycget(i, "label") for i in range(v.overlay_menu.index("end") + 1)]
    v.overlay_menu.invoke(labels.index("ghost of the previous plan"))
    assert v.overlay_vars["ghost"].get() and not overlay_items(app, "ghost")
    assert "no previous plan" in v.canvas3d.legend
    # A re-solve: a new plan for the same scenario; the one it replaced is the ghost.
    second = raw(stepped_plan(w0=(0.0, 0.0, 0.0)))
    doc.set_plan(second, doc.to_dict())
    assert doc.previous_plan is not None and doc.previous_plan.result["x"] == raw(first)["x"]
    app.replay_bar.seek(0.5)
    assert overlay_items(app, "ghost")
    assert "no previous plan" not in v.canvas3d.legend
    app.overlays_menu.invoke(labels.index("ghost of the previous plan"))  # the View menu's copy
    assert not v.overlay_vars["ghost"].get() and not overlay_items(app, "ghost")


def test_overlays_go_when_the_replay_leaves_the_plan(app):
    open_plan(app)
    app.view.set_overlay("forces", True)
    app.replay_bar.seek(0.3)
    assert overlay_items(app, "force")
    app.replay_bar.stop()
    app.view.canvas3d.draw()
    assert not overlay_items(app, "force") and app.view.canvas3d._legend_item is None


# Solve report ----------------------------------------------------------------------------

@pytest.mark.parametrize("status", ["optimal", "max_iter"])
def test_the_report_shows_the_same_violations_as_check(app, status):
    d = open_plan(app, stepped_plan(status=status))
    text = app.report_panel.text()
    expected = check_result(d)
    for line in expected.lines():
        assert line in text
    assert app.report_panel.report.violations == expected.violations
    assert expected.verdict() in text
    assert "iterations 17" in text and "objective 1.25" in text and "solver time 0.25 s" in text
    if status == "optimal":
        assert NOT_CONVERGED_MARK not in text
    else:
        assert f"{NOT_CONVERGED_MARK}: status max_iter" in text
        assert "IPOPT -1: Maximum number of iterations exceeded." in text


def test_a_solve_that_did_not_converge_can_be_viewed_marked(app):
    first = open_plan(app)
    sp, doc, rp = app.solve_panel, app.doc, app.report_panel
    sp.session.start()
    sp._sent = doc.to_dict()
    sp._started_at_load = sp._loads
    bad = raw(stepped_plan(status="max_iter", w0=(0.0, 0.1, 0.0)))
    sp.handle(("done", bad))
    settle(app)
    assert doc.plan.result["x"] == raw(first)["x"]  # the plan stays
    assert doc.attempt is not None
    assert NOT_CONVERGED_MARK in rp.title_var.get() and NOT_CONVERGED_MARK in rp.text()
    assert rp.view_button.winfo_manager() == "pack"
    rp.view_button.invoke()
    settle(app)
    assert doc.plan.result is bad and doc.plan_current and doc.attempt is None
    assert doc.previous_plan.result["x"] == raw(first)["x"]
    assert not rp.view_button.winfo_manager() and "viewed, not converged" in rp.title_var.get()
    assert NOT_CONVERGED_MARK in app.timeline_panel.status_var.get()
    rb = app.replay_bar
    rb.seek(0.5)
    assert rb.clock.time() == pytest.approx(0.5)  # it can be replayed
    assert app.view.canvas3d.legend.startswith(f"{NOT_CONVERGED_MARK} (max_iter)")  # marked in 3D too


# Export from the File menu ---------------------------------------------------------------

def patched_dialog(app, path):
    asked = []

    def ask(title, initial, filetypes, ext):
        asked.append((title, initial, filetypes, ext))
        return str(path)

    app.exports.ask_save_path = ask
    return asked


def test_export_entries_are_disabled_without_a_plan(app):
    for label in ("Export CSV…", "Save timeline plot…", "Export GIF…"):
        assert app.file_menu.entrycget(label, "state") == "disabled"
    open_plan(app)
    for label in ("Export CSV…", "Save timeline plot…", "Export GIF…"):
        assert app.file_menu.entrycget(label, "state") == "normal"


def test_export_csv_from_the_file_menu(app, tmp_path):
    d = open_plan(app)
    out = tmp_path / "plan.csv"
    asked = patched_dialog(app, out)
    app.file_menu.invoke("Export CSV…")
    settle(app)
    title, initial, filetypes, ext = asked[0]
    assert initial.endswith(".csv") and ext == ".csv" and filetypes[0] == ("CSV files", "*.csv")
    rows = list(csv.reader(io.StringIO(out.read_text())))
    assert rows[0] == list(CSV_COLUMNS)
    assert len(rows) - 1 == 101  # 1 s at 100 Hz, both ends
    assert float(rows[-1][0]) == pytest.approx(float(d["arrays"]["t"][-1]))
    assert "Wrote plan.csv: 101 rows" in app.view.status
    assert (out.stat().st_mode & 0o777) == 0o644


@pytest.mark.parametrize("ext,magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_save_timeline_plot_from_the_file_menu(app, tmp_path, ext, magic):
    open_plan(app)
    out = tmp_path / f"timeline{ext}"
    asked = patched_dialog(app, out)
    app.file_menu.invoke("Save timeline plot…")
    settle(app)
    types = [p for _, p in asked[0][2]]
    assert types[:3] == ["*.png", "*.svg", "*.pdf"]
    assert out.read_bytes()[:len(magic)] == magic and out.stat().st_size > 1000
    assert not app.errors


def test_export_gif_from_the_file_menu_runs_off_the_tk_thread(app, tmp_path):
    open_plan(app)
    app.view.set_overlay("forces", True)
    out = tmp_path / "replay.gif"
    asked = patched_dialog(app, out)
    app.file_menu.invoke("Export GIF…")
    assert asked[0][2][0] == ("GIF animation", "*.gif")
    job = app.exports.gif_jobs[0]
    assert job.window.winfo_exists()  # the progress window, while the frames render
    assert pump(app.root, until=lambda: job.state != "running", timeout=120)
    assert job.state == "done", app.errors
    with Image.open(out) as im:
        assert im.n_frames == round(1.0 * 25) + 1
    assert "replay.gif: 26 frames" in app.view.status
    assert job.replay.overlays == ("forces",)


def test_a_cancelled_gif_writes_nothing(app, tmp_path):
    open_plan(app)
    out = tmp_path / "cancelled.gif"
    patched_dialog(app, out)
    job = app.exports.export_gif()
    job.cancel_button.invoke()
    assert pump(app.root, until=lambda: job.state != "running", timeout=120)
    assert job.state == "cancelled" and not out.exists()
    assert not list(tmp_path.iterdir())  # no temporary file left either
    assert "cancelled" in app.view.status


@pytest.mark.parametrize("action,name,words", [
    ("Save timeline plot…", "plot.bmp", "unknown extension"),
    ("Export CSV…", "missing-folder/plan.csv", "does not exist"),
    ("Export GIF…", "replay.png", "unknown extension"),
])
def test_export_errors_are_messages(app, tmp_path, action, name, words):
    open_plan(app)
    patched_dialog(app, tmp_path / name)
    app.file_menu.invoke(action)
    settle(app)
    assert app.errors and words in app.errors[-1][1]
    assert not list(tmp_path.iterdir())


def test_an_export_that_fails_while_writing_is_a_message(app, tmp_path, monkeypatch):
    open_plan(app)
    patched_dialog(app, tmp_path / "plan.csv")

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("quadruped_gui.gui.export_menu.write_csv", full_disk)
    app.file_menu.invoke("Export CSV…")
    settle(app)
    assert app.errors and "No space left on device" in app.errors[-1][1]
    assert "Traceback" not in app.errors[-1][1]


def test_a_laptop_screen_keeps_the_3d_view_large():
    with running_app("thread", "1366x710+0+0") as app:
        pump(app.root, 0.3)
        assert app.view.canvas3d.canvas.winfo_height() >= 250


def test_the_plan_check_runs_in_another_process_and_gives_the_cli_figures(app):
    # numpy on thousands of knots in a thread held the GIL long enough to freeze the Tk
    # thread for seconds; the check now runs in a child process.
    import os

    from quadruped_gui.verify.check import check_result
    from quadruped_gui.scene.sampler import validated
    from quadruped_gui.gui import background

    assert background._CHECKER.call(os.getpid) != os.getpid()
    d = open_plan(app)
    rep = app.doc.plan.extra["check"]
    ref = check_result(validated(raw(d)))
    assert rep.violations == ref.violations and rep.transcription == ref.transcription
    np.testing.assert_array_equal(rep.pos_defect, ref.pos_defect)
    np.testing.assert_array_equal(rep.rot_defect_deg, ref.rot_defect_deg)


def test_the_validated_plan_does_not_wait_for_its_check(monkeypatch):
    # The report panel asks for the validated arrays on the Tk thread while a background
    # thread checks the plan; both used one lock, so a 2001-knot plan froze the window
    # for the 20 s of its check.
    import threading
    import types

    from quadruped_gui.gui import background

    release = threading.Event()
    entered = threading.Event()

    def slow_check(result):
        entered.set()
        release.wait(10)
        return "report"

    monkeypatch.setattr(background._CHECKER, "check", slow_check)
    plan = types.SimpleNamespace(result=raw(stepped_plan()), extra={})
    checker = threading.Thread(target=lambda: background.plan_check(plan), daemon=True)
    checker.start()
    assert entered.wait(10)
    got = {}
    reader = threading.Thread(target=lambda: got.update(v=background.plan_validated(plan)), daemon=True)
    reader.start()
    reader.join(5)
    done = not reader.is_alive()
    release.set()
    checker.join(10)
    assert done, "plan_validated waited for the check"
    assert "arrays" in got["v"] and plan.extra["check"] == "report"
