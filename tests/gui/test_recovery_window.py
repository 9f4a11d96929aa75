"""No work lost when the window is killed: the recovery file kept while there are unsaved
edits, written at once on SIGTERM / SIGHUP / SIGINT (the process gone within 0.5 s), offered
at the next start; an exception in a Tk callback shown and logged, the window going on."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App  # noqa: E402
from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.gui.recovery import FORMAT, left_over  # noqa: E402
from test_window import pump  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WALK = ROOT / "examples" / "walk.json"

DRIVER = textwrap.dedent("""
    import argparse, sys
    from quadruped_gui.app import run
    from quadruped_gui.gui.arguments import gui_arguments

    def ready(app):
        app.doc.subscribe(lambda changes: print("doc", app.doc.name, app.doc.modified, flush=True))
        if "--edit" in sys.argv:
            app.doc.set_name("edited-before-the-kill")
            print("edited", flush=True)
        print("ready", flush=True)

    parser = argparse.ArgumentParser()
    gui_arguments(parser)
    sys.exit(run(parser.parse_args([a for a in sys.argv[1:] if a != "--edit"]), on_ready=ready))
""")




@pytest.fixture
def app():
    root = tk.Tk()
    root.geometry("1366x740+0+0")
    a = App(root, load_scenario(WALK), str(WALK), worker_kind="thread")
    a.errors = []
    a.show_error = lambda title, text: a.errors.append((title, text))
    a.ask_yes_no_cancel = lambda title, text: False
    pump(root, 0.1)
    yield a
    if not a._closing:
        a.close()


def recovery_files(folder: Path) -> list[Path]:
    return sorted(folder.glob("recovery-*.json"))


def test_an_edit_is_kept_within_5_s_and_a_save_or_close_removes_it(app, state_dir, tmp_path):
    assert recovery_files(state_dir) == []
    t0 = time.monotonic()
    app.doc.set_name("kept")
    assert pump(app.root, until=lambda: app.recovery.exists, timeout=10)
    assert time.monotonic() - t0 < 5.0
    d = json.loads(app.recovery.path.read_text())
    assert d["format"] == FORMAT and d["scenario"]["name"] == "kept" and d["file"] == str(WALK)
    app.doc.set_name("kept again")  # refreshed
    assert pump(app.root, until=lambda: json.loads(app.recovery.path.read_text())["scenario"]["name"]
                == "kept again", timeout=10)
    assert app.save_to(str(tmp_path / "saved.json"))
    assert not app.recovery.exists  # a clean save: nothing to recover
    app.doc.set_name("again")
    assert pump(app.root, until=lambda: app.recovery.exists, timeout=10)
    app.quit()  # asked, answered "don't save": the changes were let go
    assert recovery_files(state_dir) == []


def test_undoing_back_to_the_saved_state_removes_it(app):
    app.doc.set_name("x")
    assert pump(app.root, until=lambda: app.recovery.exists, timeout=10)
    app.doc.undo()
    assert pump(app.root, until=lambda: not app.recovery.exists, timeout=10)


def left_by_a_dead_window(folder: Path, name: str, file: str | None) -> Path:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    s = load_scenario(WALK)
    s.name = name
    path = folder / f"recovery-{p.pid}-1.json"
    path.write_text(json.dumps({"format": FORMAT, "pid": p.pid, "written": time.time(), "file": file,
                                "scenario": s.to_dict()}))
    return path


def test_the_next_start_offers_the_edits_and_restores_them_unsaved(app, state_dir):
    old = left_by_a_dead_window(state_dir, "recovered", str(WALK))
    asked = []
    app.ask_yes_no = lambda title, text: asked.append(text) or True
    assert app.offer_recovery()
    assert "walk.json" in asked[0]
    assert app.doc.name == "recovered" and app.doc.modified and app.doc.path == str(WALK)
    assert "walk.json *" in app.root.title()
    assert not old.exists()  # its edits live in this window's file now
    assert json.loads(app.recovery.path.read_text())["scenario"]["name"] == "recovered"


def test_a_declined_restore_removes_the_file(app, state_dir):
    old = left_by_a_dead_window(state_dir, "recovered", None)
    app.ask_yes_no = lambda title, text: False
    assert not app.offer_recovery()
    assert not old.exists() and app.doc.name != "recovered" and not app.doc.modified
    app.ask_yes_no = lambda title, text: pytest.fail("nothing is left to offer")
    assert not app.offer_recovery()


def test_an_exception_in_a_callback_is_shown_logged_and_the_window_goes_on(app, caplog):
    def broken():
        raise ZeroDivisionError("a bug in a panel")

    with caplog.at_level(logging.ERROR):
        app.root.after(0, broken)
        pump(app.root, 0.2)
    assert app.errors and "ZeroDivisionError: a bug in a panel" in app.errors[0][1]
    assert any("ZeroDivisionError" in r.getMessage() and "Traceback" in r.getMessage() for r in caplog.records)
    assert app.root.winfo_exists()
    app.doc.set_name("still editing")
    pump(app.root, 0.1)
    assert app.doc.name == "still editing"


# Real signals, the window in its own process ------------------------------------------------
def start(tmp_path, *args, state_dir):
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    env = dict(os.environ, QUADRUPED_GUI_CONFIG_DIR=str(tmp_path / "config"), QUADRUPED_GUI_STATE_DIR=str(state_dir),
               PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, str(script), *args], cwd=tmp_path, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def read_until(proc, word: str, timeout: float = 60.0) -> list[str]:
    """The lines of ``proc``'s output up to the one starting with ``word``; an
    ``AssertionError`` after ``timeout`` s (a window that prints nothing never hangs the test:
    the lines are read in a thread)."""
    lines: list[str] = []
    found = threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line.strip())
            if line.startswith(word):
                found.set()
                return
        found.set()  # the output ended

    threading.Thread(target=read, daemon=True).start()
    found.wait(timeout)
    if lines and lines[-1].startswith(word):
        return list(lines)
    raise AssertionError(f"no {word!r} from the window within {timeout:g} s: {lines}")


def children(pid: int) -> set[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return {int(x) for x in out.split()}


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (ended, not yet reaped by its parent) counts as gone
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def window_title(pid: int, name: str, timeout: float = 30.0) -> str | None:
    """The id of a window of ``pid`` whose title contains ``name``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        out = subprocess.run(["xdotool", "search", "--onlyvisible", "--pid", str(pid), "--name", name],
                             capture_output=True, text=True).stdout.split()
        if out:
            return out[0]
        time.sleep(0.1)
    return None


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP", "SIGINT"])
def test_a_kill_keeps_the_edits_and_the_next_start_offers_them(tmp_path, state_dir, signame):
    proc = start(tmp_path, str(WALK), "--edit", state_dir=state_dir)
    second = None
    try:
        read_until(proc, "ready")
        end = time.monotonic() + 30  # the solver's child is up (started 0.4 s after the window)
        while time.monotonic() < end and not children(proc.pid):
            time.sleep(0.05)
        kids = children(proc.pid)
        assert kids, "the solver process did not start"
        assert recovery_files(state_dir) == []  # not yet written: the signal must write it
        t0 = time.monotonic()
        proc.send_signal(getattr(signal, signame))
        proc.wait(timeout=10)
        gone_after = time.monotonic() - t0
        assert gone_after <= 0.5, f"the window's process took {gone_after:.2f} s to end"
        files = recovery_files(state_dir)
        assert len(files) == 1 and files[0].name.startswith(f"recovery-{proc.pid}-")
        d = json.loads(files[0].read_text())
        assert d["scenario"]["name"] == "edited-before-the-kill" and d["file"] == str(WALK)
        end = time.monotonic() + 2.0
        while time.monotonic() < end and any(alive(k) for k in kids):
            time.sleep(0.05)
        left = {k: Path(f"/proc/{k}/cmdline").read_text().replace("\0", " ") for k in kids if alive(k)}
        assert not left, f"a child outlived the window by 2 s: {left}"

        # The next start asks; Return answers yes; the edits are back, unsaved.
        second = start(tmp_path, state_dir=state_dir)
        dialog = window_title(second.pid, "Recover unsaved changes")
        assert dialog, "the next start did not offer the recovered edits"
        subprocess.run(["xdotool", "windowfocus", "--sync", dialog], capture_output=True, timeout=10)
        subprocess.run(["xdotool", "key", "Return"], check=True, timeout=10)  # the default button: Yes
        lines = read_until(second, "doc edited-before-the-kill True")
        assert lines
        assert window_title(second.pid, "walk.json *"), "the restored edits are not shown as unsaved"
        assert not files[0].exists()
        end = time.monotonic() + 10
        while time.monotonic() < end and not recovery_files(state_dir):
            time.sleep(0.05)
        assert [p.name.split("-")[1] for p in recovery_files(state_dir)] == [str(second.pid)]
        second.send_signal(signal.SIGTERM)
        second.wait(timeout=10)
        assert left_over(state_dir)[0].scenario.name == "edited-before-the-kill"
    finally:
        for p in (proc, second):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
