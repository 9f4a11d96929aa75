"""Small widgets the panels share: a validated entry, a fixed-height message line, a
tooltip and a vertically scrolling frame."""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk
from typing import Callable

ERROR_COLOUR = "#c62828"
INFO_COLOUR = "#455a64"
STALE_COLOUR = "#8d6e63"


class MessageLine:
    """Messages in a box of fixed height under a form: showing or clearing one never
    moves the fields (the form does not reflow). ``set(source, text)`` shows a message
    of one source (a field), ``""`` clears it; all current messages show, one a line."""

    def __init__(self, parent, lines: int = 2, width: int = 400, colour: str = ERROR_COLOUR,
                 grow: bool = False):
        font_h = 16
        self._min_height = lines * font_h + 4
        self.grow = grow  # taller than ``lines`` when a message needs it (never cut mid-sentence)
        self.frame = ttk.Frame(parent, height=self._min_height, width=width)
        self.frame.grid_propagate(False)
        self.frame.pack_propagate(False)
        self.var = tk.StringVar()
        self.label = ttk.Label(self.frame, textvariable=self.var, foreground=colour, justify="left",
                               anchor="nw", wraplength=width - 8)
        self.label.pack(fill="both", expand=True)
        self.frame.bind("<Configure>", self._resized, add="+")
        self._messages: dict = {}

    def _resized(self, event) -> None:
        self.label.configure(wraplength=max(event.width - 8, 50))
        if self.grow:
            self.frame.after_idle(self.fit_height)

    def fit_height(self) -> None:
        """With ``grow``: as tall as the wrapped text needs, never below ``lines``."""
        try:
            need = max(self._min_height, self.label.winfo_reqheight() + 4)
            if int(self.frame.cget("height")) != need:
                self.frame.configure(height=need)
        except tk.TclError:  # the window is gone
            pass

    def set(self, source, text: str) -> None:
        if text:
            self._messages[source] = text
        else:
            self._messages.pop(source, None)
        self.var.set("\n".join(self._messages.values()))
        if self.grow:
            self.frame.after_idle(self.fit_height)

    def clear(self) -> None:
        self._messages.clear()
        self.var.set("")

    def get(self) -> str:
        return self.var.get()


class Field:
    """One validated entry. ``commit_fn(text)`` applies the text and returns an error
    message or None; ``live_fn(text)`` (optional) runs on every keystroke (a preview).

    A refused value is reported on ``messages`` under this field, the entry turns pink
    and shows the previous text again. The message goes as soon as a value is accepted,
    including the one that was there before.
    """

    def __init__(self, parent, name: str, commit_fn: Callable[[str], str | None], messages: MessageLine,
                 live_fn: Callable[[str], None] | None = None, width: int = 10):
        self.name = name
        self.var = tk.StringVar()
        self.entry = ttk.Entry(parent, textvariable=self.var, width=width)
        self.messages = messages
        self.commit_fn = commit_fn
        self.live_fn = live_fn
        self.committed = ""
        self.error = ""
        self._quiet = False
        self.entry.bind("<Return>", lambda e: self.commit())
        self.entry.bind("<KP_Enter>", lambda e: self.commit())
        self.entry.bind("<FocusOut>", lambda e: self.commit())
        self.var.trace_add("write", self._live)

    def set(self, text: str) -> None:
        """Show and accept ``text`` (from the document)."""
        self._quiet = True
        try:
            self.var.set(text)
        finally:
            self._quiet = False
        self.committed = text
        self.set_error("")

    def set_error(self, message: str) -> None:
        self.error = message
        self.messages.set(self, message)
        self.entry.state(["invalid"] if message else ["!invalid"])

    def _live(self, *_):
        if not self._quiet and self.live_fn is not None:
            self.live_fn(self.var.get())

    @property
    def dirty(self) -> bool:
        return self.var.get() != self.committed

    def commit(self) -> bool:
        """Validate the text; True when accepted (or unchanged)."""
        text = self.var.get()
        if text == self.committed:
            self.set_error("")  # the value shown is a good one
            return True
        error = self.commit_fn(text)
        if error:
            shown = self.committed
            self.set(shown)
            self.set_error(f"{error} — kept {shown}")
            if self.live_fn is not None:
                self.live_fn(shown)
            return False
        self.committed = text
        self.set_error("")
        return True


def commit_fields(fields) -> bool:
    """Commit every field whose text was edited; True when all were accepted (each
    refused one keeps its error message)."""
    ok = True
    for f in fields:
        if f.dirty:
            ok = f.commit() and ok
    return ok


class Tooltip:
    """A small text shown while the pointer rests on a widget."""

    def __init__(self, widget, text: str, delay_ms: int = 600):
        self.widget, self.text, self.delay = widget, text, delay_ms
        self._job = None
        self._tip = None
        widget.bind("<Enter>", self._schedule, add="+")
        widget.bind("<Leave>", self._hide, add="+")
        widget.bind("<ButtonPress>", self._hide, add="+")
        widget.bind("<Destroy>", self._hide, add="+")

    def _schedule(self, _event=None):
        self._cancel()
        self._job = self.widget.after(self.delay, self._show)

    def _cancel(self):
        if self._job is not None:
            try:
                self.widget.after_cancel(self._job)
            except tk.TclError:
                pass
            self._job = None

    def _show(self):
        self._job = None
        if self._tip is not None or not self.widget.winfo_exists():
            return
        x = self.widget.winfo_rootx() + 10
        y = self.widget.winfo_rooty() + self.widget.winfo_height() + 4
        self._tip = tw = tk.Toplevel(self.widget)
        tw.wm_overrideredirect(True)
        tw.wm_geometry(f"+{x}+{y}")
        tk.Label(tw, text=self.text, background="#ffffe0", relief="solid", borderwidth=1,
                 justify="left", padx=4, pady=2).pack()

    def _hide(self, _event=None):
        self._cancel()
        if self._tip is not None:
            try:
                self._tip.destroy()
            except tk.TclError:
                pass
            self._tip = None


class ScrollFrame:
    """A frame (``self.inner``) that scrolls vertically inside ``self.frame`` when it is
    taller than the space given; the wheel scrolls it while the pointer is over it."""

    def __init__(self, parent, width: int = 460):
        self.frame = ttk.Frame(parent)
        self.canvas = tk.Canvas(self.frame, highlightthickness=0, width=width, borderwidth=0)
        self.scroll = ttk.Scrollbar(self.frame, orient="vertical", command=self.canvas.yview)
        self.canvas.configure(yscrollcommand=self.scroll.set)
        self.canvas.grid(row=0, column=0, sticky="nsew")
        self.scroll.grid(row=0, column=1, sticky="ns")
        self.frame.rowconfigure(0, weight=1)
        self.frame.columnconfigure(0, weight=1)
        self.inner = ttk.Frame(self.canvas)
        self._win = self.canvas.create_window(0, 0, window=self.inner, anchor="nw")
        self.inner.bind("<Configure>", lambda e: self._update())
        self.canvas.bind("<Configure>", lambda e: self._update())
        self.frame.bind_all("<Button-4>", lambda e: self._wheel(e, -1), add="+")
        self.frame.bind_all("<Button-5>", lambda e: self._wheel(e, 1), add="+")
        self.frame.bind_all("<MouseWheel>", lambda e: self._wheel(e, -1 if e.delta > 0 else 1), add="+")

    def _update(self) -> None:
        c = self.canvas
        c.itemconfigure(self._win, width=c.winfo_width())
        bbox = (0, 0, c.winfo_width(), self.inner.winfo_reqheight())
        c.configure(scrollregion=bbox)
        if self.inner.winfo_reqheight() <= c.winfo_height():
            c.yview_moveto(0.0)
            self.scroll.grid_remove()
        else:
            self.scroll.grid()

    def _inside(self, event) -> bool:
        w = event.widget
        try:
            path = str(w)
        except Exception:
            return False
        # Widgets that scroll or zoom themselves keep the wheel.
        if isinstance(w, tk.Canvas) and w is not self.canvas:
            return False
        return path.startswith(str(self.canvas))

    def _wheel(self, event, direction: int) -> None:
        if self._inside(event) and self.inner.winfo_reqheight() > self.canvas.winfo_height():
            self.canvas.yview_scroll(direction * 2, "units")

    def see(self, widget) -> None:
        """Scroll so that ``widget`` (inside ``inner``) shows."""
        self.canvas.update_idletasks()
        y = widget.winfo_rooty() - self.inner.winfo_rooty()
        h = max(self.inner.winfo_reqheight(), 1)
        top = self.canvas.canvasy(0)
        if y < top or y + widget.winfo_height() > top + self.canvas.winfo_height():
            self.canvas.yview_moveto(max(0.0, (y - 20) / h))
