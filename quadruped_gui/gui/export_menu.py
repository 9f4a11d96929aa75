"""Exports of the document's plan, for the File menu: Export CSV…, Save timeline plot…
(png, svg, pdf) and Export GIF….

The slow parts run off the Tk thread: the CSV and the GIF's frames in a background
thread (the GIF with a progress window that can cancel it), the plot's fidelity strip
(``check``'s RK4 per step) likewise, then the figure is drawn on the Tk thread (one
draw). Every failure is a message (``show_error``), never a traceback; files are
written atomically.
"""

from __future__ import annotations

import logging
import threading
import tkinter as tk
from pathlib import Path
from tkinter import filedialog, ttk
from typing import Callable, Sequence

from ..outputs.animate import DEFAULT_FPS, Cancelled, Replay, write_gif
from ..files.atomic import check_output_path
from ..errors import InputError
from ..outputs.export import DEFAULT_RATE, write_csv
from ..outputs.timeline import DEFAULT_STRIPS, FORMATS, Timeline
from .background import Background, fidelity_of, plan_check, plan_validated
from .document import Document

log = logging.getLogger(__name__)

CSV_FILETYPES = [("CSV files", "*.csv"), ("All files", "*")]
PLOT_FILETYPES = [("PNG image", "*.png"), ("SVG image", "*.svg"), ("PDF document", "*.pdf"), ("All files", "*")]
GIF_FILETYPES = [("GIF animation", "*.gif"), ("All files", "*")]
PLOT_SIZE = (1200, 1000)  # px at 100 dpi
MENU_LABELS = ("Export CSV…", "Save timeline plot…", "Export GIF…")


class ExportActions:
    """The export actions on ``doc.plan``. ``show_error(title, text)`` and
    ``show_info(text)`` report; ``overlays()`` the overlays the GIF draws (the 3D
    view's); ``cursor_time()`` the replay time to mark on the plot (or None)."""

    def __init__(self, root, doc: Document, show_error: Callable[[str, str], None],
                 show_info: Callable[[str], None] = lambda text: None,
                 overlays: Callable[[], Sequence[str]] = lambda: (),
                 cursor_time: Callable[[], float | None] = lambda: None):
        self.root, self.doc = root, doc
        self.show_error, self.show_info = show_error, show_info
        self.overlays, self.cursor_time = overlays, cursor_time
        self.bg = Background(root)
        self.menu: tk.Menu | None = None
        self.gif_jobs: list[GifJob] = []
        # Dialogs (tests replace this): (title, initial file name, filetypes, extension) → path or "".
        self.ask_save_path = lambda title, initial, filetypes, ext: filedialog.asksaveasfilename(
            parent=root, title=title, filetypes=filetypes, defaultextension=ext, initialfile=initial)
        doc.subscribe(self._changed)

    def add_to_menu(self, menu: tk.Menu) -> None:
        """The three entries, at the end of ``menu``; enabled while there is a plan."""
        self.menu = menu
        menu.add_command(label=MENU_LABELS[0], command=self.export_csv)
        menu.add_command(label=MENU_LABELS[1], command=self.save_plot)
        menu.add_command(label=MENU_LABELS[2], command=self.export_gif)
        self._changed(frozenset({"plan"}))

    def _changed(self, changes) -> None:
        if self.menu is None or not {"plan", "loaded"} & changes:
            return
        state = "normal" if self.doc.plan is not None else "disabled"
        for label in MENU_LABELS:
            self.menu.entryconfigure(label, state=state)

    # Helpers ---------------------------------------------------------------------------
    def _plan_or_say(self, what: str):
        plan = self.doc.plan
        if plan is None:
            self.show_error(f"Nothing to {what}", "There is no solved motion yet: press START or open a result.")
            return None, None
        try:
            return plan, plan_validated(plan)
        except Exception as e:
            self.show_error(f"Cannot {what}", f"This plan cannot be exported: {e}")
            return None, None

    def _ask(self, title: str, plan, suffix: str, filetypes) -> str:
        name = (plan.result.get("name") or "plan") + suffix
        path = self.ask_save_path(title, name, filetypes, suffix)
        return str(path) if path else ""

    def _checked(self, path: str, title: str, suffixes) -> bool:
        try:
            check_output_path(path, "file name", suffixes)
            return True
        except InputError as e:
            self.show_error(title, str(e))
            return False

    def _failed(self, title: str, path: str, error: BaseException) -> None:
        if isinstance(error, (InputError, OSError, ValueError)):
            self.show_error(title, f"{path}: {error}")
        else:
            log.error("%s failed: %r", title, error)
            self.show_error(title, f"{path}: {type(error).__name__}: {error}")

    # CSV -------------------------------------------------------------------------------
    def export_csv(self, path: str | None = None, rate: float = DEFAULT_RATE):
        """Ask for a file (unless given) and write the plan sampled at ``rate`` Hz
        (``export.write_csv``) in a background thread; returns the job (None if not started)."""
        plan, d = self._plan_or_say("export")
        if plan is None:
            return None
        path = path or self._ask("Export CSV", plan, ".csv", CSV_FILETYPES)
        if not path or not self._checked(path, "Cannot export the CSV", (".csv",)):
            return None
        self.show_info(f"Writing {Path(path).name}…")
        return self.bg.run(lambda: write_csv(d, path, rate),
                           lambda n: self.show_info(f"Wrote {Path(path).name}: {n} rows at {rate:g} Hz"),
                           lambda e: self._failed("Cannot export the CSV", path, e))

    # Plot ------------------------------------------------------------------------------
    def save_plot(self, path: str | None = None, strips: Sequence[str] = DEFAULT_STRIPS):
        """Ask for a file (unless given) and save the timeline figure (png, svg or pdf by
        the extension) with every strip; the fidelity is computed off the Tk thread."""
        plan, d = self._plan_or_say("plot")
        if plan is None:
            return None
        path = path or self._ask("Save timeline plot", plan, ".png", PLOT_FILETYPES)
        if not path or not self._checked(path, "Cannot save the plot", FORMATS):
            return None
        self.show_info(f"Saving {Path(path).name}…")
        cursor = self.cursor_time()

        def draw(report):
            try:
                tl = Timeline(d, strips, size_px=PLOT_SIZE, fidelity=fidelity_of(report))
                if cursor is not None:
                    tl.set_cursor(cursor)
                tl.save(path)
            except Exception as e:
                self._failed("Cannot save the plot", path, e)
                return
            self.show_info(f"Wrote the timeline plot {Path(path).name}")

        return self.bg.run(lambda: plan_check(plan), draw, lambda e: self._failed("Cannot save the plot", path, e))

    # GIF -------------------------------------------------------------------------------
    def export_gif(self, path: str | None = None, fps: float = DEFAULT_FPS, speed: float = 1.0):
        """Ask for a file (unless given) and render the replay as a GIF in a background
        thread, with a progress window (Cancel stops it; nothing is written then).
        Draws the overlays chosen in the 3D view. Returns the ``GifJob`` (or None)."""
        plan, d = self._plan_or_say("export")
        if plan is None:
            return None
        path = path or self._ask("Export GIF", plan, ".gif", GIF_FILETYPES)
        if not path or not self._checked(path, "Cannot export the GIF", (".gif",)):
            return None
        overlays = tuple(self.overlays())
        ghost = None
        if "ghost" in overlays:
            try:
                ghost = plan_validated(self.doc.previous_plan) if self.doc.previous_plan is not None else None
            except Exception:
                ghost = None
            if ghost is None:
                overlays = tuple(o for o in overlays if o != "ghost")
        try:
            replay = Replay(d, overlays, ghost)
        except Exception as e:
            self._failed("Cannot export the GIF", path, e)
            return None
        job = GifJob(self, replay, path, fps, speed)
        self.gif_jobs.append(job)
        job.start()
        return job

    def close(self) -> None:
        for job in list(self.gif_jobs):
            job.cancel()
        self.bg.close()


class GifJob:
    """One GIF being rendered: a thread draws the frames (``animate.write_gif``), a small
    window shows the progress and offers Cancel. ``state``: running, done, cancelled,
    failed."""

    def __init__(self, owner: ExportActions, replay: Replay, path: str, fps: float, speed: float):
        self.owner, self.replay, self.path, self.fps, self.speed = owner, replay, path, fps, speed
        self.state = "running"
        self.done_frames, self.total_frames = 0, 0
        self.frames: int | None = None
        self._stop = threading.Event()
        self._after = None
        root = owner.root
        self.window = top = tk.Toplevel(root)
        top.title("Export GIF — quadruped-gui")
        top.transient(root)
        top.resizable(False, False)
        f = ttk.Frame(top, padding=10)
        f.pack(fill="both", expand=True)
        ttk.Label(f, text=f"Rendering {Path(path).name}").pack(anchor="w")
        self.bar = ttk.Progressbar(f, orient="horizontal", length=320, mode="determinate", maximum=1.0)
        self.bar.pack(fill="x", pady=6)
        self.label_var = tk.StringVar(value="starting…")
        ttk.Label(f, textvariable=self.label_var).pack(anchor="w")
        self.cancel_button = ttk.Button(f, text="Cancel", command=self.cancel)
        self.cancel_button.pack(anchor="e", pady=(6, 0))
        top.protocol("WM_DELETE_WINDOW", self.cancel)

    def start(self) -> None:
        self.owner.bg.run(self._work, self._done, self._error)
        self._tick()

    def _progress(self, done: int, total: int) -> bool:  # in the worker thread: no widgets
        self.done_frames, self.total_frames = done, total
        return not self._stop.is_set()

    def _work(self) -> int:
        return write_gif(self.replay, self.path, self.fps, self.speed, progress=self._progress)

    def _tick(self) -> None:
        self._after = None
        if self.state != "running":
            return
        n, total = self.done_frames, self.total_frames
        try:
            if total:
                self.bar.configure(value=n / total)
                self.label_var.set(f"frame {n} of {total}")
            self._after = self.window.after(100, self._tick)
        except tk.TclError:
            pass

    def cancel(self) -> None:
        """Stop rendering (the file is not written)."""
        if self.state == "running":
            self._stop.set()
            self.label_var.set("cancelling…")

    def _finish(self, state: str) -> None:
        self.state = state
        if self in self.owner.gif_jobs:
            self.owner.gif_jobs.remove(self)
        if self._after is not None:
            try:
                self.window.after_cancel(self._after)
            except tk.TclError:
                pass
        try:
            self.window.destroy()
        except tk.TclError:
            pass

    def _done(self, frames: int) -> None:
        self.frames = frames
        self._finish("done")
        self.owner.show_info(f"Wrote {Path(self.path).name}: {frames} frames at {self.fps:g} fps")

    def _error(self, error: BaseException) -> None:
        if isinstance(error, Cancelled):
            self._finish("cancelled")
            self.owner.show_info(f"GIF export cancelled; {Path(self.path).name} was not written")
            return
        self._finish("failed")
        self.owner._failed("Cannot export the GIF", self.path, error)
