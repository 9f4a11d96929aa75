"""The replay bar: play/pause, loop, speed, the time slider and the time shown.

It replays the document's plan while the plan is current (solved for the edited
scenario); an out-of-date plan is played only while ``play_stale()`` says so (live
mode: the previous plan plays, greyed, until the new one arrives, which then plays on
from the same time). Each frame calls ``draw_frame(t)``
(the 3D view and the grid's playhead draw it); ``on_stop()`` runs when the replay
leaves the plan (back to the preview of the edited scenario).
"""

from __future__ import annotations

import time
import tkinter as tk
from tkinter import ttk
from typing import Callable

import numpy as np

from .logic import SPEEDS, ReplayClock
from .document import Document
from .widgets import Tooltip

FRAME_MS = 15
PLAY, PAUSE = "▶ play", "❚❚ pause"


class ReplayBar:
    """In ``self.frame``: replay of ``doc.plan`` at the chosen speed, in real time."""

    def __init__(self, parent, doc: Document, draw_frame: Callable[[float], None],
                 on_stop: Callable[[], None] = lambda: None, play_stale: Callable[[], bool] = lambda: False):
        self.doc, self.draw_frame, self.on_stop = doc, draw_frame, on_stop
        self.play_stale = play_stale
        self.clock: ReplayClock | None = None
        self.stats: dict = {}
        self.active = False  # frames of the plan are on screen (not the preview)
        self._plan = None  # the plan the clock is for
        # The time a playing replay was at when an edit put its plan out of date: the
        # next plan for the edited scenario (START, or live mode) plays on from there.
        self._resume_at: float | None = None
        self._job = None
        self._quiet = False
        self.frame = f = ttk.Frame(parent)
        self.play_button = ttk.Button(f, text=PLAY, command=self.toggle, width=9)
        self.play_button.pack(side="left")
        Tooltip(self.play_button, "Play / pause the solved motion (Space)")
        self.loop_var = tk.BooleanVar(value=False)
        ttk.Checkbutton(f, text="loop", variable=self.loop_var).pack(side="left", padx=(4, 4))
        ttk.Label(f, text="speed").pack(side="left", padx=(4, 2))
        # Each speed with its multiplier ("fast (2×)"); ``speed_name`` is the SPEEDS key.
        self.speed_labels = {name: f"{name} ({factor:g}×)" for name, factor in SPEEDS.items()}
        # As wide as before the multipliers: the slider and the time keep their room at 1024 px.
        self.speed_var = tk.StringVar(value=self.speed_labels["normal"])
        sp = ttk.Combobox(f, values=tuple(self.speed_labels.values()), textvariable=self.speed_var,
                          width=10, state="readonly")
        sp.pack(side="left")
        sp.bind("<<ComboboxSelected>>", lambda e: self.set_speed(self.speed_name))
        self.time_var = tk.DoubleVar(value=0.0)
        self.slider = ttk.Scale(f, from_=0.0, to=1.0, orient="horizontal", variable=self.time_var,
                                command=self._slider_moved, takefocus=False)
        self.slider.pack(side="left", fill="x", expand=True, padx=6)
        # A click on the trough jumps there (Tk's default steps and auto-repeats).
        self.slider.bind("<ButtonPress-1>", self._slider_press)
        self.slider.bind("<B1-Motion>", self._slider_press)
        # Not a Tab stop: the window's ←/→/Home/End move the replay wherever the focus is.
        Tooltip(self.slider, "Drag or click to choose the time (←/→ one step, Home/End)")
        self.label_var = tk.StringVar(value="t = –")
        ttk.Label(f, textvariable=self.label_var, width=18).pack(side="left")
        doc.subscribe(self._changed)
        self._changed({"plan"})

    # The plan --------------------------------------------------------------------------
    @property
    def can_play(self) -> bool:
        return self.doc.plan is not None and (self.doc.plan_current or bool(self.play_stale()))

    def refresh(self) -> None:
        """``play_stale`` may have changed (live mode toggled): play or stop accordingly."""
        self._changed({"plan"})

    @property
    def playing(self) -> bool:
        return self.clock is not None and self.clock.playing

    @property
    def duration(self) -> float:
        return self.clock.duration if self.clock is not None else 0.0

    def _changed(self, changes) -> None:
        if "plan" not in changes and "loaded" not in changes:
            return
        plan = self.doc.plan
        if plan is not None and (self.clock is None or self._plan is not plan):
            resume = self._resume_at if "loaded" not in changes else None
            if resume is None and "loaded" not in changes and self.playing:
                resume = self.clock.time()  # the new plan plays on from where the old one was
            self._resume_at = None
            self._plan = plan
            self.stop(to_preview=False)
            self.clock = ReplayClock(plan.trajectory.duration, SPEEDS[self.speed_name])
            self.slider.configure(to=max(plan.trajectory.duration, 1e-6))
            if self.can_play:
                self.active = True
                if resume is None:
                    self._draw(0.0)
                else:
                    self.play()
                    self.seek(min(resume, plan.trajectory.duration))
        elif plan is None:
            self._plan = None
            self._resume_at = None
            self.stop()
            self.clock = None
            self.label_var.set("t = –")
        elif not self.can_play:
            if self.playing:
                self._resume_at = self.clock.time()
            self.stop()
        elif self.active and not self.playing and self.clock is not None:
            self._draw(self.clock.time())  # paused: the frame again, greyed or not
        self._update_controls()

    def _update_controls(self) -> None:
        on = self.can_play
        for w in (self.play_button, self.slider):
            w.state(["!disabled"] if on else ["disabled"])
        self.play_button.configure(text=PAUSE if self.playing else PLAY)
        if self.doc.plan is not None and not on:
            self.label_var.set("plan out of date")
        elif on and self.clock is not None and self.label_var.get() == "plan out of date":
            self._show_time(self.clock.time())  # current again (an undo): the time, at once

    # Actions ---------------------------------------------------------------------------
    @property
    def speed_name(self) -> str:
        """The speed chosen: a ``SPEEDS`` key."""
        shown = self.speed_var.get()
        return next((n for n, label in self.speed_labels.items() if label == shown),
                    shown if shown in SPEEDS else "normal")

    def set_speed(self, name: str) -> None:
        self.speed_var.set(self.speed_labels[name])
        if self.clock is not None:
            self.clock.set_speed(SPEEDS[name])

    def play(self, from_start: bool = False) -> None:
        """Play (from the start, or on from where it is; from the start when at the end)."""
        if not self.can_play:
            return
        self.clock.set_speed(SPEEDS[self.speed_name])
        self.active = True
        self.clock.play(0.0 if from_start else None)
        self.stats = {"frames": 0, "wall_start": time.perf_counter(), "speed": self.clock.speed}
        self._schedule()
        self._update_controls()

    def pause(self) -> None:
        if self.clock is not None and self.clock.playing:
            self.clock.pause()
        self._cancel()
        self._update_controls()

    def toggle(self) -> None:
        if self.playing:
            self.pause()
        else:
            self.play()

    def seek(self, t: float) -> None:
        """Show the plan at time ``t`` (s); playing goes on from there."""
        if not self.can_play:
            return
        self.active = True
        self.clock.seek(t)
        if not self.clock.playing:
            self._draw(self.clock.time())

    def step(self, knots: int) -> None:
        """Move by whole knots (±1: one frame of the plan)."""
        if not self.can_play:
            return
        self.pause()
        t = self.doc.plan.trajectory.t
        now = self.clock.time()
        k = int(np.searchsorted(t - t[0], now + (1e-9 if knots > 0 else -1e-9), side="right" if knots > 0 else "left"))
        k = k if knots > 0 else k - 1
        k = min(max(k, 0), len(t) - 1)
        self.seek(float(t[k] - t[0]))

    def home(self) -> None:
        self.pause()
        self.seek(0.0)

    def end(self) -> None:
        self.pause()
        self.seek(self.duration)

    def stop(self, to_preview: bool = True) -> None:
        self._cancel()
        if self.clock is not None and self.clock.playing:
            self.clock.pause()
        if to_preview and self.active:
            self.active = False
            self.on_stop()
        self._update_controls()

    # Frames ----------------------------------------------------------------------------
    def _schedule(self) -> None:
        self._cancel()
        self._job = self.frame.after(1, self._frame)

    def _cancel(self) -> None:
        if self._job is not None:
            try:
                self.frame.after_cancel(self._job)
            except tk.TclError:
                pass
            self._job = None

    def _frame(self) -> None:
        self._job = None
        if self.clock is None or not self.can_play:
            return
        t = self.clock.time()
        self._draw(t)
        self.stats["frames"] = self.stats.get("frames", 0) + 1
        if t >= self.clock.duration - 1e-12:  # judged on the drawn time, so the end is drawn
            self.stats["wall_end"] = time.perf_counter()
            if self.loop_var.get():
                self.clock.play(0.0)
                self.stats = {"frames": 0, "wall_start": time.perf_counter(), "speed": self.clock.speed}
            else:
                self.clock.pause()
                self._update_controls()
                return
        # Land the last frame on the motion's end rather than up to a frame late.
        left_ms = (self.clock.duration - self.clock.time()) / max(self.clock.speed, 1e-9) * 1000.0
        self._job = self.frame.after(int(max(1, min(FRAME_MS, left_ms))), self._frame)

    def _draw(self, t: float) -> None:
        self.draw_frame(t)
        self._quiet = True
        try:
            self.time_var.set(t)
        finally:
            self._quiet = False
        self._show_time(t)

    def _show_time(self, t: float) -> None:
        self.label_var.set(f"t = {t:5.2f} / {self.clock.duration:.2f} s")

    def _slider_moved(self, value) -> None:
        if not self._quiet:
            self.seek(float(value))

    def _slider_press(self, event) -> str:
        if self.can_play:
            self.seek(float(self.slider.get(event.x, event.y)))
        return "break"

    def close(self) -> None:
        self._cancel()
