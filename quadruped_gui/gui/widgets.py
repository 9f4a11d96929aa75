"""Small widgets the panels share: a validated entry, a fixed-height message line, a
tooltip and a vertically scrolling frame."""

from __future__ import annotations

import tkinter as tk
import tkinter.font as tkfont
from tkinter import ttk
from typing import Callable

ERROR_COLOUR = "#c62828"
INFO_COLOUR = "#455a64"
STALE_COLOUR = "#8d6e63"


class MessageLine:
    """Messages in a box of fixed height under a form. ``set(source, text)`` shows a
    message of one source (a field), ``""`` clears it; all current messages show, one a
    line. With ``follow`` (a form whose fields sit on even grid rows, an empty odd row
    under each) the box moves to the row under the field of the newest message, in view
    while that field is edited, and back home under the form once no field has one: the
    form's height never changes, and the field being edited and those above it never move."""

    def __init__(self, parent, lines: int = 2, width: int = 400, colour: str = ERROR_COLOUR,
                 follow: bool = False, grow: bool = False):
        font_h = max(16, tkfont.nametofont("TkDefaultFont", root=parent).metrics("linespace") + 1)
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
        self.follow = follow
        self._home: dict | None = None  # the box's grid place under the form
        self.under = None  # the field the box is under (follow), or None: at home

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
            self._messages.pop(source, None)
            self._messages[source] = text  # the newest last
        else:
            self._messages.pop(source, None)
        self.var.set("\n".join(self._messages.values()))
        if self.grow:
            self.frame.after_idle(self.fit_height)
        if self.follow:
            self._move()

    def _move(self) -> None:
        """Under the field of the newest message, or home."""
        fields = [s for s in self._messages if hasattr(s, "entry")]
        if self._home is None:
            info = self.frame.grid_info()
            if not info:
                return
            self._home = {k: info[k] for k in ("in", "row", "column", "columnspan", "sticky", "pady")}
        if fields:
            entry = fields[-1].entry
            info = entry.grid_info()
            master = info["in"]
            self.frame.grid(in_=master, row=int(info["row"]) + 1, column=0,
                            columnspan=max(master.grid_size()[0], 1), sticky="we", pady=(0, 2))
            self.frame.lift()
            self.under = fields[-1]
            entry.after_idle(lambda: reveal(entry, self.frame, select=False))
        elif self.under is not None:
            self.frame.grid(**{("in_" if k == "in" else k): v for k, v in self._home.items()})
            self.under = None

    def clear(self) -> None:
        self._messages.clear()
        self.var.set("")

    def get(self) -> str:
        return self.var.get()


def scale_factor(widget) -> float:
    """How much larger than at Tk's standard scaling (96 dpi, 1.333 pixels a point) this
    display draws: ``tk scaling`` 2.0 (a 150 % desktop) gives 1.5. Screens of up to
    about 105 dpi give 1 (the sizes the window was designed at)."""
    try:
        factor = float(widget.tk.call("tk", "scaling")) / (96 / 72)
    except (tk.TclError, ValueError):
        return 1.0
    return factor if factor >= 1.1 else 1.0


def scaled(widget, px: float) -> int:
    """``px`` (a size designed at the standard scaling) in this display's pixels."""
    return int(round(px * scale_factor(widget)))


def reveal(widget, *also, select: bool = True) -> None:
    """Bring ``widget`` into view: each notebook tab holding it selected (``select``),
    and each ``ScrollFrame`` holding it scrolled so that it (and ``also``, the widgets
    shown with it, such as its message) shows."""
    chain, w = [], widget
    while w is not None:
        chain.append(w)
        w = w.master
    if select:
        for w in reversed(chain):
            if w.master is not None and w.master.winfo_class() == "TNotebook":
                w.master.select(w)
    for w in chain:
        sf = getattr(w, "scroll_frame", None)
        if sf is not None:
            sf.see(widget, *also)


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
        self.label = name  # how messages name it ("Robot › mass"); the forms set it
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
        self.inner.scroll_frame = self  # widgets.reveal finds it from a widget inside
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

    def see(self, widget, *also) -> None:
        """Scroll so that ``widget`` (inside ``inner``) shows, and ``also`` under it
        when they fit together."""
        self.canvas.update_idletasks()
        y = widget.winfo_rooty() - self.inner.winfo_rooty()
        bottom = max([y + widget.winfo_height()] + [a.winfo_rooty() - self.inner.winfo_rooty()
                                                    + a.winfo_reqheight() for a in also])
        h = max(self.inner.winfo_reqheight(), 1)
        top, view = self.canvas.canvasy(0), self.canvas.winfo_height()
        if y < top or bottom > top + view:
            new = y - 20 if bottom - y + 20 > view or y < top else bottom - view + 4
            self.canvas.yview_moveto(max(0.0, new / h))
