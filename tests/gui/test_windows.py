"""File › New window: independent windows in one process (each its own document, undo,
solver and recovery file); closing one keeps the others; closing the last quits (the Tk
main loop returns); Open recent › In a new window."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App  # noqa: E402
from quadruped_gui.gui.worker import ThreadSolver  # noqa: E402
from test_window import pump  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WALK = ROOT / "examples" / "walk.json"




def quiet(app: App) -> App:
    app.errors = []
    app.show_error = lambda title, text: app.errors.append((title, text))
    app.ask_yes_no_cancel = lambda title, text: False  # "don't save"
    return app


@pytest.fixture
def first():
    root = tk.Tk()
    root.geometry("1366x740+0+0")
    a = quiet(App(root, worker_kind="thread"))
    a.windows.new_worker = lambda: ThreadSolver()
    pump(root, 0.1)
    yield a
    for w in list(a.windows.open):
        w.close()


def alive(widget) -> bool:
    try:
        return bool(widget.winfo_exists())
    except tk.TclError:
        return False


def test_a_new_window_is_independent(first):
    second = quiet(first.new_window())
    pump(first.root, 0.2)
    assert isinstance(second.root, tk.Toplevel) and second.root.winfo_ismapped()
    assert second.doc is not first.doc and second.worker is not first.worker
    assert second.recovery.path != first.recovery.path
    assert second.windows is first.windows and first.windows.open == [first, second]
    name = first.doc.name
    second.doc.set_name("edited in the second")
    pump(first.root, 0.05)
    assert first.doc.name == name and not first.doc.modified
    assert second.doc.modified and "untitled *" in second.root.title()
    assert " *" not in first.root.title()
    assert first.doc.undo_label is None and second.doc.undo_label is not None
    # Each window's keys drive its own document: Ctrl+Z in the second undoes there only.
    first.doc.set_name("edited in the first")
    second.root.focus_force()
    pump(first.root, 0.05)
    second.root.event_generate("<Control-z>")
    pump(first.root, 0.05)
    assert second.doc.name == name and first.doc.name == "edited in the first"
    # Each keeps its own recovery file.
    assert pump(first.root, until=lambda: first.recovery.exists, timeout=10)
    assert json.loads(first.recovery.path.read_text())["scenario"]["name"] == "edited in the first"
    assert not second.recovery.exists


def test_closing_the_first_window_keeps_the_second_running(first):
    second = quiet(first.new_window())
    pump(first.root, 0.1)
    tk_root = first.root
    first.close_window()
    pump(second.root, 0.1)
    assert first._closing and not second._closing
    assert alive(tk_root) and not tk_root.winfo_ismapped()  # hidden: the second lives on it
    assert alive(second.root) and second.root.winfo_ismapped()
    assert first.windows.open == [second]
    second.doc.set_name("still editing")  # the second window still works: edits, title, keys
    pump(second.root, 0.05)
    assert "untitled *" in second.root.title()
    second.root.focus_force()
    pump(second.root, 0.05)
    second.root.event_generate("<Control-z>")
    pump(second.root, 0.05)
    assert second.doc.name != "still editing"
    second.close_window()
    assert not alive(tk_root)  # the last window took the Tk root with it


def test_closing_the_new_window_keeps_the_first(first):
    second = quiet(first.new_window())
    pump(first.root, 0.1)
    top = second.root
    second.doc.set_name("unsaved")
    second.ask_yes_no_cancel = lambda title, text: None  # Cancel: the window stays
    assert not second.close_window() and alive(top)
    second.ask_yes_no_cancel = lambda title, text: False
    assert second.close_window()
    pump(first.root, 0.1)
    assert not alive(top) and alive(first.root) and first.windows.open == [first]
    first.doc.set_name("first goes on")
    pump(first.root, 0.05)
    assert "untitled *" in first.root.title()


def test_quit_closes_every_window_and_a_cancel_stops_it(first):
    second = quiet(first.new_window())
    second.doc.set_name("unsaved")
    second.ask_yes_no_cancel = lambda title, text: None
    assert not first.quit()
    assert first.windows.open == [second]  # the first (nothing unsaved) closed, the second asked
    second.ask_yes_no_cancel = lambda title, text: False
    assert second.quit()
    assert first.windows.open == []


def test_open_recent_in_a_new_window(first, tmp_path):
    first.recent.add(str(WALK), "scenario")
    first.doc.set_name("this one stays")
    first._fill_recent()
    m = first.recent_menu
    labels = [m.entrycget(i, "label") for i in range(m.index("end") + 1) if m.type(i) != "separator"]
    assert labels[-1] == "In a new window" and "walk.json" in labels[0]
    mn = first.recent_new_menu
    assert "walk.json" in mn.entrycget(0, "label")
    mn.invoke(0)
    pump(first.root, 0.1)
    assert len(first.windows.open) == 2
    second = first.windows.open[1]
    assert second.doc.path == str(WALK) and second.doc.name == "walk"
    assert first.doc.name == "this one stays" and first.doc.path is None
    assert "walk.json" in second.root.title()
    # A file gone: said, and no window left behind for it.
    gone = tmp_path / "gone.json"
    gone.write_text(WALK.read_text())
    first.recent.add(str(gone), "scenario")
    gone.unlink()
    assert not first.open_recent("scenario", str(gone), new_window=True)
    assert len(first.windows.open) == 2 and first.errors


def test_file_menu_and_keys_offer_a_new_window(first):
    labels = [first.file_menu.entrycget(i, "label") for i in range(first.file_menu.index("end") + 1)
              if first.file_menu.type(i) == "command"]
    assert "New window" in labels and "Close window" in labels
    first.root.focus_force()
    pump(first.root, 0.05)
    first.root.event_generate("<Control-N>")
    assert pump(first.root, until=lambda: len(first.windows.open) == 2, timeout=5)


DRIVER = textwrap.dedent("""
    import argparse, sys
    from quadruped_gui.app import run
    from quadruped_gui.gui.arguments import gui_arguments

    def ready(app):
        second = app.new_window()
        second.ask_yes_no_cancel = app.ask_yes_no_cancel = lambda title, text: False
        second.doc.set_name("second")
        print("windows", len(app.windows.open), app.doc.name, second.doc.name, flush=True)
        app.root.after(300, lambda: (app.close_window(), print("closed the first", flush=True)))
        second.root.after(900, lambda: (print("second alive", second.root.winfo_exists(), flush=True),
                                        second.close_window()))

    parser = argparse.ArgumentParser()
    gui_arguments(parser)
    code = run(parser.parse_args(["--worker", "thread"]), on_ready=ready)
    print("mainloop returned", code, flush=True)
    sys.exit(code)
""")


def test_closing_the_last_window_returns_from_the_main_loop(state_dir, config_dir):
    import os
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", DRIVER], env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("windows 2 ") and lines[0].endswith(" second")
    assert "untitled" in lines[0] and lines[1:] == ["closed the first", "second alive 1", "mainloop returned 0"]
