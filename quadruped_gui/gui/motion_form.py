"""The motion form: the timing (total time, cycle T, gait T, dt: each list offers only
values that divide the one above) and the initial and final poses (CoM position, ZYX
Euler angles; "stand on terrain" sets z to the nominal height over the ground). Every accepted value is one undoable edit of the document."""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk
from typing import Callable

from .logic import cascade_timing, fmt, parse_number
from ..errors import InputError
from ..schedule.gait import TOTAL_TIMES, Timing
from ..files.scenario import Pose
from .document import Document
from .terrain_edit import stand_height
from .widgets import INFO_COLOUR, Field, MessageLine, Tooltip, commit_fields

TIMING_KEYS = (("total", "total time"), ("cycle", "cycle T"), ("gait", "gait T"), ("dt", "dt"))
POSES = (("initial", "initial state"), ("final", "final state"))


class MotionForm:
    """In ``self.frame``. ``on_preview(which, pose)`` runs while a pose is typed."""

    def __init__(self, parent, doc: Document, on_preview: Callable[[str, Pose], None] | None = None):
        self.doc = doc
        self.on_preview = on_preview or (lambda which, pose: None)
        self.frame = ttk.Frame(parent, padding=6)
        timing = ttk.Frame(self.frame)
        timing.grid(row=0, column=0, sticky="w")
        self.timing_vars: dict[str, tk.StringVar] = {}
        self.timing_boxes: dict[str, ttk.Combobox] = {}
        self.timing_info: dict[str, tk.StringVar] = {}
        for row, (key, label) in enumerate(TIMING_KEYS):
            ttk.Label(timing, text=label).grid(row=row, column=0, sticky="w", padx=(0, 4))
            var = tk.StringVar()
            box = ttk.Combobox(timing, textvariable=var, width=5, state="readonly")  # "0.025"
            box.grid(row=row, column=1, sticky="w", pady=1)
            box.bind("<<ComboboxSelected>>", lambda e, k=key: self._timing_chosen(k))
            ttk.Label(timing, text="s").grid(row=row, column=2, sticky="w", padx=(2, 4))
            info = tk.StringVar()
            ttk.Label(timing, textvariable=info, foreground=INFO_COLOUR).grid(row=row, column=3, sticky="w")
            self.timing_vars[key], self.timing_boxes[key], self.timing_info[key] = var, box, info
        self.timing_boxes["total"].configure(values=[f"{v:g}" for v in TOTAL_TIMES])

        poses = ttk.Frame(self.frame)
        poses.grid(row=1, column=0, sticky="we", pady=(8, 0))
        self.frame.columnconfigure(0, weight=1)
        note = ttk.Label(poses, text="orientation: ZYX Euler angles (deg), about the world Z, then Y, then X "
                                     "(R = Rx·Ry·Rz)", foreground=INFO_COLOUR,
                         wraplength=420, justify="left")
        note.grid(row=0, column=0, columnspan=8, sticky="w")
        # The note wraps at the form's width (a side panel 360 px wide at 1024 px).
        poses.bind("<Configure>", lambda e: note.configure(wraplength=min(420, max(e.width - 4, 200))), add="+")
        # A refused value's message shows under its field's row (the rows are 2, 4, 6, …).
        self.messages = MessageLine(self.frame, lines=2, width=420, follow=True)
        self.fields: dict[str, Field] = {}
        self.stand_buttons: dict[str, ttk.Button] = {}
        row = 2
        for which, title in POSES:
            ttk.Label(poses, text=title, style="Head.TLabel").grid(row=row, column=0, sticky="w", pady=(4, 0))
            b = ttk.Button(poses, text="stand on terrain", style="Small.TButton",
                           command=lambda w=which: self.stand_on_terrain(w))
            b.grid(row=row, column=1, columnspan=7, sticky="e", pady=(4, 0))
            Tooltip(b, "Set z to the robot's nominal height (Robot tab: CoM above the feet) over the terrain "
                       "under its feet")
            self.stand_buttons[which] = b
            row += 2
            for part, names, unit in (("p", "xyz", "m"), ("e", "zyx", "deg")):
                ttk.Label(poses, text="position" if part == "p" else "orientation").grid(
                    row=row, column=0, sticky="w", padx=(0, 4))
                for i, axis in enumerate(names):
                    key = f"{which}.{part}{axis}"
                    f = Field(poses, key, lambda text, k=key: self._commit_pose(k, text), self.messages,
                              lambda text, w=which: self._live_pose(w), width=5)
                    ttk.Label(poses, text=axis).grid(row=row, column=1 + 2 * i, sticky="e", padx=(4, 1))
                    f.entry.grid(row=row, column=2 + 2 * i, sticky="we", pady=1)  # wider when there is room
                    f.label = f"Motion › {which} {'position' if part == 'p' else 'orientation'} {axis}"
                    self.fields[key] = f
                ttk.Label(poses, text=unit).grid(row=row, column=7, sticky="w", padx=(2, 0))
                row += 2
        for col in (2, 4, 6):
            poses.columnconfigure(col, weight=1, minsize=0)
        poses.columnconfigure(8, weight=3)  # entries at most a little wider than the room they need
        self.messages.frame.grid(row=2, column=0, sticky="we", pady=(2, 0))
        doc.subscribe(self._changed)
        self._show_timing(doc.timing)
        self._show_poses()

    # Document → form -------------------------------------------------------------------
    def _changed(self, changes) -> None:
        if "timing" in changes:
            self._show_timing(self.doc.timing)
        if "poses" in changes:
            self._show_poses()

    def _show_timing(self, timing: Timing) -> None:
        _, offered = cascade_timing(timing.total_time, timing.cycle_period, timing.gait_period, timing.dt)
        self.timing_vars["total"].set(f"{timing.total_time:g}")
        for key, value in (("cycle", timing.cycle_period), ("gait", timing.gait_period), ("dt", timing.dt)):
            self.timing_boxes[key].configure(values=[f"{v:g}" for v in offered[key]])
            self.timing_vars[key].set(f"{value:g}")
        n = timing.n_cycles
        self.timing_info["total"].set("")
        self.timing_info["cycle"].set(f"= {n} cycle{'s' if n != 1 else ''}")
        self.timing_info["gait"].set(f"= {timing.n_slots} slots ({timing.slots_per_cycle} per cycle)")
        self.timing_info["dt"].set(f"= {timing.n_knots} knots, {37 * timing.n_knots - 12} variables")

    def _show_poses(self) -> None:
        for which, _ in POSES:
            pose = self.doc.pose(which)
            for part, names, values in (("p", "xyz", pose.position), ("e", "zyx", pose.euler_zyx_deg)):
                for axis, v in zip(names, values):
                    f = self.fields[f"{which}.{part}{axis}"]
                    if f.committed != fmt(v):
                        f.set(fmt(v))

    # Form → document -------------------------------------------------------------------
    def _timing_chosen(self, key: str) -> None:
        try:
            vals = [float(self.timing_vars[k].get()) for k, _ in TIMING_KEYS]
            timing, _ = cascade_timing(*vals)
        except (InputError, ValueError) as e:
            self._show_timing(self.doc.timing)
            self.timing_info[key].set(str(e))
            return
        self.doc.set_timing(timing)

    def _pose_texts(self, which: str, key: str | None = None, text: str | None = None,
                    live: bool = False) -> dict:
        out = {}
        for part, names in (("p", "xyz"), ("e", "zyx")):
            for axis in names:
                k = f"{which}.{part}{axis}"
                out[k] = self.fields[k].var.get() if live else self.fields[k].committed
        if key is not None:
            out[key] = text
        return out

    @staticmethod
    def pose_from_texts(which: str, texts: dict) -> Pose:
        pos = [parse_number(f"{which} position {a}", texts[f"{which}.p{a}"]) for a in "xyz"]
        eul = [parse_number(f"{which} orientation {a}", texts[f"{which}.e{a}"]) for a in "zyx"]
        if pos[2] <= 0.0:
            raise InputError(f"{which} position z: the CoM must be above the ground (z > 0), got {pos[2]:g}")
        return Pose(tuple(pos), tuple(eul))

    def _commit_pose(self, key: str, text: str) -> str | None:
        which = key.split(".")[0]
        try:
            pose = self.pose_from_texts(which, self._pose_texts(which, key, text))
        except InputError as e:
            return str(e)
        # Keep the full values of the other axes (the entries may show them rounded).
        old = self.doc.pose(which)
        pos, eul = list(old.position), list(old.euler_zyx_deg)
        part, axis = key.split(".")[1][0], key.split(".")[1][1]
        if part == "p":
            pos["xyz".index(axis)] = pose.position["xyz".index(axis)]
        else:
            eul["zyx".index(axis)] = pose.euler_zyx_deg["zyx".index(axis)]
        self.doc.set_pose(which, Pose(tuple(pos), tuple(eul)))
        return None

    def _live_pose(self, which: str) -> None:
        """Preview: the robot moves as the user types (valid texts only)."""
        try:
            pose = self.pose_from_texts(which, self._pose_texts(which, live=True))
        except InputError:
            pose = self.doc.pose(which)
        self.on_preview(which, pose)

    def stand_on_terrain(self, which: str) -> bool:
        """The pose's z set to the model's nominal height over the terrain under its
        nominal feet (``terrain_edit.stand_height``): one undoable edit."""
        self.commit_all()
        pose = self.doc.pose(which)
        z = stand_height(self.doc.model, self.doc.terrain, pose.position, pose.quat)
        if abs(z - pose.position[2]) < 1e-9:
            return False
        return self.doc.set_pose(which, Pose((pose.position[0], pose.position[1], z), pose.euler_zyx_deg),
                                 label=f"{which}: stand on terrain")

    def commit_all(self) -> bool:
        return commit_fields(self.fields.values())
