"""The window's keys: bound on each window (its toplevel's tag, never ``bind_all``), so
that several windows each drive their own replay; a widget clicked with the mouse hands
the keyboard focus back to the window, so that the replay keys keep working after a
click on play, fit or START (Tab still reaches every button, and Space then presses
the button reached); Ctrl+A selects all in a field.
"""

from __future__ import annotations

import tkinter as tk
from typing import Callable

# Widgets that take the keys as text: the replay keys leave them alone.
TEXT_CLASSES = frozenset({"TEntry", "Entry", "TSpinbox", "Spinbox", "Text", "Listbox", "Treeview"})
# Widgets that Space presses when they hold the focus (reached with Tab).
PRESS_CLASSES = frozenset({"TButton", "Button", "TCheckbutton", "Checkbutton", "TRadiobutton",
                           "Radiobutton", "TMenubutton", "Menubutton"})
# Widgets whose arrows are their own while they hold the focus (reached with Tab).
ARROW_CLASSES = frozenset({"TNotebook"})
# Widgets that take the focus on a mouse click and are handed back to the window after it.
CLICK_CLASSES = PRESS_CLASSES | frozenset({"TScale", "Scale", "TNotebook", "TScrollbar", "Scrollbar"})
ENTRY_CLASSES = ("TEntry", "Entry", "TSpinbox", "Spinbox", "TCombobox")


def widget_class(widget) -> str:
    try:
        return widget.winfo_class() if widget is not None else ""
    except (tk.TclError, AttributeError, KeyError):
        return ""


def takes_text(widget) -> bool:
    """True when ``widget`` takes typed keys itself (a field, an editable list box)."""
    cls = widget_class(widget)
    if cls == "TCombobox":
        try:
            return not widget.instate(["readonly"])
        except tk.TclError:
            return False
    return cls in TEXT_CLASSES


def focus_of(window) -> tk.Misc | None:
    try:
        return window.focus_get()
    except (tk.TclError, KeyError):  # the focus is in a menu or a popdown (no Python widget)
        return None


class WindowKeys:
    """The keys of one toplevel ``window``.

    ``bind(sequences, action)``: ``action()`` runs on those keys anywhere in the window.
    ``bind_replay(sequence, action, press=False)``: a replay key, which does nothing
    while the focus is in a field (or, for the arrows, in a tab row reached with Tab); a
    ``press`` key (Space) also leaves a button reached with Tab to press itself.
    """

    def __init__(self, window: tk.Misc):
        self.window = window
        self.bound: list[str] = []
        window.bind("<ButtonRelease-1>", self._after_click, add="+")
        window.bind("<<ComboboxSelected>>", self._after_choice, add="+")

    def bind(self, sequences, action: Callable[[], object]) -> None:
        for seq in (sequences,) if isinstance(sequences, str) else sequences:
            self.window.bind(seq, lambda e, a=action: self._run(a), add="+")
            self.bound.append(seq)

    def bind_replay(self, sequence: str, action: Callable[[], object], press: bool = False) -> None:
        self.window.bind(sequence, lambda e, a=action: self._replay(a, press), add="+")
        self.bound.append(sequence)

    @staticmethod
    def _run(action) -> str:
        action()
        return "break"

    def _replay(self, action, press: bool) -> str | None:
        w = focus_of(self.window)
        cls = widget_class(w)
        if takes_text(w) or (press and cls in PRESS_CLASSES) or (not press and cls in ARROW_CLASSES):
            return None  # the widget's own binding has the key
        action()
        return "break"

    def _after_click(self, event) -> None:
        """A click on a button, a slider or a tab: the keyboard focus goes back to the
        window (unless the click's action moved it elsewhere, e.g. into a field)."""
        w = event.widget
        if isinstance(w, tk.Misc) and widget_class(w) in CLICK_CLASSES and focus_of(self.window) is w:
            self.window.focus_set()

    def _after_choice(self, event) -> None:
        """A choice made in a read-only list: the focus goes back to the window."""
        w = event.widget
        if isinstance(w, tk.Misc) and not takes_text(w):
            w.after_idle(self._refocus, w)

    def _refocus(self, w) -> None:
        try:
            if focus_of(self.window) in (w, None):
                self.window.focus_set()
        except tk.TclError:
            pass


def _select_all(event) -> str:
    w = event.widget
    try:
        w.selection_range(0, "end")
        w.icursor("end")
    except tk.TclError:
        return ""
    return "break"


def bind_select_all(misc: tk.Misc) -> None:
    """Ctrl+A selects the whole text of every field (Tk's default moves to the line's start)."""
    for cls in ENTRY_CLASSES:
        for seq in ("<Control-a>", "<Control-A>"):
            misc.bind_class(cls, seq, _select_all)
