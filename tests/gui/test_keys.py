"""The window's keys after mouse clicks, Tab, START and in fields (issue: keys that always work)."""

from __future__ import annotations

import contextlib

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import FIELD_KEYS, KEYS, App  # noqa: E402
from quadruped_gui.gui.logic import AppState  # noqa: E402
from test_window import SilentWorker, matching_plan, pump, show_tab  # noqa: E402


class CountingWorker(SilentWorker):
    """Takes each job and sends nothing; counts the solves started."""

    def __init__(self):
        self.starts = 0

    def start(self, scenario_dict, settings=None, warm_start=None):
        self.starts += 1

    def warm_up(self):
        pass


@contextlib.contextmanager
def keys_app(geometry="1366x740+0+0"):
    root = tk.Tk()
    root.geometry(geometry)
    worker = CountingWorker()
    a = App(root, worker=worker)
    a.ask_yes_no_cancel = lambda title, text: False
    a.errors = []
    a.show_error = lambda title, text: a.errors.append((title, text))
    try:
        pump(root, 0.2)
        root.focus_force()
        pump(root, 0.1)
        yield a, worker
    finally:
        if not a._closing:
            a.close()


def click(widget, x=None, y=None) -> None:
    """A left click as the mouse gives it: press and release over the widget."""
    widget.update()
    x = widget.winfo_width() // 2 if x is None else x
    y = widget.winfo_height() // 2 if y is None else y
    widget.event_generate("<Enter>", x=x, y=y)
    widget.event_generate("<ButtonPress-1>", x=x, y=y)
    widget.event_generate("<ButtonRelease-1>", x=x, y=y)
    widget.update()


def press(app, key: str) -> None:
    """A key as the keyboard gives it: to the widget that holds the focus."""
    w = app.root.focus_get() or app.root
    w.event_generate(key)
    w.update()


def assert_replay_keys_work(app, after: str) -> None:
    rb = app.replay_bar
    rb.pause()
    rb.seek(0.5)
    for key, expected in (("<Right>", 0.55), ("<Left>", 0.5), ("<End>", 1.0), ("<Home>", 0.0)):
        press(app, key)
        assert rb.clock.time() == pytest.approx(expected), f"{key} after {after}"
    press(app, "<space>")
    assert rb.playing, f"Space after {after}"
    press(app, "<space>")
    assert not rb.playing, f"Space again after {after}"


def test_the_replay_keys_work_after_a_click_on_each_replay_bar_control():
    with keys_app() as (app, _):
        matching_plan(app, 1.0)
        rb = app.replay_bar
        controls = [w for w in rb.frame.winfo_children() if w.winfo_class() in ("TButton", "TCheckbutton")]
        assert rb.play_button in controls and len(controls) >= 2
        for w in controls:
            click(w)
            assert app.root.focus_get() is not w, w  # the click did not keep the focus
            if rb.playing:
                rb.pause()
            assert_replay_keys_work(app, f"a click on {w.cget('text')}")
        click(rb.slider, x=rb.slider.winfo_width() // 3)
        assert_replay_keys_work(app, "a click on the slider")
        rb.speed_var.set(rb.speed_labels["fast"])
        combo = [w for w in rb.frame.winfo_children() if w.winfo_class() == "TCombobox"][0]
        combo.focus_set()
        combo.event_generate("<<ComboboxSelected>>")
        pump(app.root, 0.05)
        assert app.root.focus_get() is not combo
        assert_replay_keys_work(app, "choosing a speed")
        for name in ("fit", "top"):  # the view's buttons too
            b = [w for w in app.view.camera.winfo_children() if str(w.cget("text")) == name][0]
            click(b)
            assert_replay_keys_work(app, f"a click on {name}")


def test_space_after_a_start_click_plays_or_pauses_and_never_starts_a_solve():
    with keys_app() as (app, worker):
        matching_plan(app, 1.0)
        rb, start = app.replay_bar, app.solve_panel.start_button
        click(start)
        assert worker.starts == 1 and app.state is AppState.SOLVING
        assert app.root.focus_get() is not start
        press(app, "<space>")
        assert rb.playing and worker.starts == 1
        press(app, "<space>")
        assert not rb.playing and worker.starts == 1
        app.cancel_solve()


def test_a_button_reached_with_tab_takes_space_and_the_arrows_still_replay():
    with keys_app() as (app, worker):
        matching_plan(app, 1.0)
        rb = app.replay_bar
        rb.play_button.focus_set()  # as Tab reaches it
        pump(app.root, 0.05)
        assert str(rb.play_button.tk_focusNext()) != ""  # the buttons stay Tab stops
        assert rb.play_button.cget("takefocus") in ("", "ttk::takefocus") or rb.play_button.cget("takefocus")
        press(app, "<space>")  # the button presses itself: play, once
        assert rb.playing
        press(app, "<space>")
        assert not rb.playing
        rb.seek(0.5)
        press(app, "<Right>")
        assert rb.clock.time() == pytest.approx(0.55)
        start = app.solve_panel.start_button
        start.focus_set()
        press(app, "<space>")  # START reached with Tab: Space presses it
        assert worker.starts == 1
        app.cancel_solve()


def test_tab_reaches_the_replay_buttons():
    with keys_app() as (app, _):
        matching_plan(app, 1.0)
        rb = app.replay_bar
        seen = set()
        w = rb.play_button
        w.focus_set()
        for _ in range(400):
            w = w.tk_focusNext()
            if w is None or w is rb.play_button:
                break
            seen.add(str(w))
        assert str(app.solve_panel.start_button) in seen
        assert str(rb.slider) not in seen  # the window's arrows move it wherever the focus is


def test_keys_in_a_field_stay_in_the_field_and_ctrl_a_selects_all():
    with keys_app() as (app, _):
        matching_plan(app, 1.0)
        rb = app.replay_bar
        f = app.motion_form.fields["final.px"]
        show_tab(f.entry)
        f.entry.focus_force()
        pump(app.root, 0.05)
        rb.seek(0.5)
        for key in ("<Right>", "<Left>", "<End>", "<Home>", "<space>"):
            press(app, key)
        assert rb.clock.time() == pytest.approx(0.5) and not rb.playing
        f.var.set("3.0")
        f.entry.icursor(1)
        press(app, "<Control-a>")
        assert f.entry.selection_present()
        assert f.entry.index("sel.first") == 0 and f.entry.index("sel.last") == len("3.0")
        for ch in "2.5":
            f.entry.event_generate("<KeyPress>", keysym={".": "period"}.get(ch, ch))
        assert f.var.get() == "2.5"  # typing replaced the whole text


def test_help_lists_exactly_the_keys_bound_on_the_window():
    with keys_app() as (app, _):
        declared = set(app.keys.bound)
        assert all(app.root.bind(seq) for seq in declared)
        bound_keys = {seq for seq in app.root.bind() if "Key" in seq}  # as Tk spells them
        assert len(bound_keys) == len(declared)  # no key bound that Help › Keys does not list
        shown = {k for k, _ in KEYS}
        assert shown == set(app._key_actions())
        app.show_help()
        pump(app.root)
        text = app.help_window.winfo_children()[0].get("1.0", "end")
        for k, _ in KEYS + FIELD_KEYS:
            assert k in text
        app.help_window.destroy()
        # Not bind_all: a second window's keys are its own.
        assert "<space>" not in app.root.bind_all() and "<Left>" not in app.root.bind_all()
