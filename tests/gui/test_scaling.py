"""Tk's scaling respected (issue: the window on a laptop screen): at 150 % (``tk scaling``
1.5 × the display's, as ``--scaling 1.5`` sets it) the window opened on a 1920 × 1080
screen shows every control of the side panel and the replay bar whole."""

from __future__ import annotations

import contextlib

import pytest

tk = pytest.importorskip("tkinter")

from quadruped_gui.app import App, window_size  # noqa: E402
from test_window import inside_window, pump  # noqa: E402

CONTROLS = ("TLabel", "TButton", "TCheckbutton", "TCombobox", "TEntry", "TSpinbox", "Menubutton", "Canvas",
            "TScale")


@contextlib.contextmanager
def scaled_app(factor):
    root = tk.Tk()
    default = float(root.tk.call("tk", "scaling"))
    root.tk.call("tk", "scaling", factor * default)
    w, h = window_size(1920, 1080)
    root.geometry(f"{w}x{h}+0+0")
    a = App(root, worker_kind="thread")
    a.ask_yes_no_cancel = lambda title, text: False
    try:
        pump(root, 0.5)
        yield a
    finally:
        # The scaling is the display's, kept for the process's next windows: put it back.
        root.tk.call("tk", "scaling", default)
        if not a._closing:
            a.close()


def cut(app, top) -> list:
    """The controls under ``top`` shown on screen but outside the window or narrower or
    lower than they ask to be."""
    out = []
    scrolled = [sf.canvas for sf in app.side_scrolls.values()]

    def placed(c) -> bool:
        """Inside the window; in a scrolled tab, across it (the tab scrolls to the rest)."""
        canvas = next((k for k in scrolled if str(c).startswith(str(k) + ".")), None)
        if canvas is None:
            return inside_window(app, c)
        x0 = canvas.winfo_rootx()
        return x0 <= c.winfo_rootx() and c.winfo_rootx() + c.winfo_width() <= x0 + canvas.winfo_width() + 1

    def walk(w):
        for c in w.winfo_children():
            if not c.winfo_viewable():
                continue
            if c.winfo_class() in CONTROLS:
                if not placed(c):
                    out.append((str(c), "outside"))
                elif c.winfo_width() + 1 < c.winfo_reqwidth() or c.winfo_height() + 1 < c.winfo_reqheight():
                    out.append((str(c), c.winfo_width(), c.winfo_reqwidth(), c.winfo_height(), c.winfo_reqheight()))
            walk(c)

    walk(top)
    return out


@pytest.fixture
def config_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(tmp_path))


def test_at_150_percent_the_side_panel_and_replay_bar_are_whole(config_dir):
    with scaled_app(1.5) as app:
        assert app.side_frame.winfo_width() > 480  # grew with the text
        for name, tab in app.side_tabs.items():
            app.side.select(tab)
            pump(app.root, 0.2)
            assert cut(app, app.side_frame) == [], name
        assert cut(app, app.replay_bar.frame) == []
        assert app.replay_bar.slider.winfo_width() >= 150  # room to drag
        # The 3D view keeps most of the window.
        assert app.view.canvas3d.canvas.winfo_width() >= 0.45 * app.root.winfo_width()


def test_the_message_box_under_a_form_holds_its_lines_at_150_percent(config_dir):
    with scaled_app(1.5) as app:
        mf = app.model_form
        app.side.select(app.side_tabs["Robot"])
        from test_window import type_in
        type_in(mf.fields["mass"], "-3")
        pump(app.root, 0.2)
        lab = mf.messages.label
        assert "mass" in mf.messages.get()
        assert lab.winfo_reqheight() <= mf.messages.frame.winfo_height() + 2
