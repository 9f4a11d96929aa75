"""The Robot tab: the robot selector, then the seed's form (one entry per row of
``model.fields.MODEL_FIELDS``, "adjust I", "show", "default") or a robot's (its mass,
inertia and stand height as overrides, the fields both share, its derived values and
its legs, folded). Every accepted value and every robot chosen is one undoable edit of
the document."""

from __future__ import annotations

import os
import tkinter as tk
from pathlib import Path
from tkinter import ttk
from typing import Callable

from ..errors import InputError
from ..model import robot_choice as rc
from ..model.fields import MODEL_FIELDS, model_from_values, model_values
from ..model.robot import library_ids
from ..model.robot_model import SHARED_FIELDS
from ..srbd import LEGS, Model
from .document import Document
from .widgets import ERROR_COLOUR, INFO_COLOUR, Field, MessageLine, commit_fields

SEED_CHOICE = "seed (the original box)"
FILE_CHOICE = "robot file…"
#: The robot form's rows: the robot's own numbers, then the fields a seed and a robot share.
ROBOT_ROWS = rc.ROBOT_FIELDS + SHARED_FIELDS
WRAP = 420  # px: the most a wrapped label takes (less when the panel is narrower)
MESSAGE_WIDTH = 300  # px the message box asks for (it takes the form's width)


class _Wraps:
    """Labels that wrap at the width the tab shows (at most ``WRAP``): the width of the
    form's parent (a scrolling frame's inner frame, as wide as its view) less each label's
    indent, so a narrow panel never cuts one (a label's own width would only grow)."""

    def __init__(self, parent, padding: int):
        self.labels: list[tuple[ttk.Label, int]] = []
        self.padding = padding
        self.width = WRAP
        parent.bind("<Configure>", self._resized, add="+")

    def add(self, label: ttk.Label, indent: int = 0) -> ttk.Label:
        self.labels.append((label, indent))
        label.configure(wraplength=self._length(indent))
        return label

    def _length(self, indent: int) -> int:
        return max(120, min(WRAP, self.width - 2 * self.padding - indent - 4))

    def _resized(self, event) -> None:
        if event.width > 1 and event.width != self.width:
            self.width = event.width
            for label, indent in self.labels:
                label.configure(wraplength=self._length(indent))


class ModelForm:
    """In ``self.frame``. ``on_preview(model)`` runs while a value is typed (a valid
    model, or the document's when the text is not valid yet); ``ask_file()`` returns the
    path of a robot file to open ("" when cancelled)."""

    def __init__(self, parent, doc: Document, on_preview: Callable[[Model], None] | None = None,
                 ask_file: Callable[[], str] | None = None):
        self.doc = doc
        self.on_preview = on_preview or (lambda model: None)
        self.ask_file = ask_file or (lambda: "")
        self.frame = ttk.Frame(parent, padding=6)
        self.frame.columnconfigure(0, weight=1)
        self.wraps = _Wraps(parent, padding=6)
        self._build_selector()
        self._build_seed()
        self._build_robot()
        self.model_window = None
        self._kind = None
        doc.subscribe(self._changed)
        self._show(doc.model)

    # Building ----------------------------------------------------------------------------
    def _build_selector(self) -> None:
        top = ttk.Frame(self.frame)
        top.grid(row=0, column=0, sticky="we", pady=(0, 4))
        ttk.Label(top, text="robot").pack(side="left", padx=(0, 6))
        self.robot_var = tk.StringVar()
        self.selector = ttk.Combobox(top, textvariable=self.robot_var, state="readonly", width=24)
        self.selector.pack(side="left")
        self.selector.bind("<<ComboboxSelected>>", lambda e: self.choose(self.robot_var.get()))
        self.files: list[str] = []  # robot files chosen in this window (absolute paths), newest first
        # A robot that could not be opened; and the offer to stand the start and goal at the
        # new robot's height.
        self.selector_error = tk.StringVar()
        self.selector_message = self.wraps.add(ttk.Label(self.frame, textvariable=self.selector_error,
                                                         foreground=ERROR_COLOUR, justify="left"))
        self.prompt = ttk.Frame(self.frame)
        self.prompt_var = tk.StringVar()
        self.wraps.add(ttk.Label(self.prompt, textvariable=self.prompt_var, foreground=INFO_COLOUR,
                                 justify="left")).grid(row=0, column=0, sticky="w")
        buttons = ttk.Frame(self.prompt)
        buttons.grid(row=1, column=0, sticky="w", pady=(2, 0))
        self.heights_button = ttk.Button(buttons, text="set both", command=self.set_stand_heights)
        self.heights_button.pack(side="left")
        ttk.Button(buttons, text="keep them", command=self.hide_prompt).pack(side="left", padx=(4, 0))

    def _build_seed(self) -> None:
        f = self.seed_frame = ttk.Frame(self.frame)
        # A refused value's message shows under its field (the rows are 0, 2, 4, …).
        f.columnconfigure(2, weight=1)  # the spare width right of the units: the messages span it
        self.seed_messages = MessageLine(f, lines=2, width=MESSAGE_WIDTH, follow=True)
        self.seed_fields: dict[str, Field] = {}
        for i, row in enumerate(MODEL_FIELDS):
            self.seed_fields[row.key] = self._field(f, 2 * i, row, self.seed_messages, self._commit, self._live)
        n = 2 * len(MODEL_FIELDS)
        self.seed_messages.frame.grid(row=n, column=0, columnspan=3, sticky="we", pady=(2, 0))
        buttons = ttk.Frame(f)
        buttons.grid(row=n + 1, column=0, columnspan=3, sticky="w", pady=(2, 0))
        self.adjust_button = ttk.Button(buttons, text="adjust I", command=self.adjust_inertia)
        self.adjust_button.pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="show", command=self.show_model).pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="default", command=self.default_model).pack(side="left")
        self.info_var = tk.StringVar()
        self.wraps.add(ttk.Label(f, textvariable=self.info_var, foreground=INFO_COLOUR,
                                 justify="left")).grid(row=n + 2, column=0, columnspan=3, sticky="w", pady=(4, 0))

    def _build_robot(self) -> None:
        f = self.robot_frame = ttk.Frame(self.frame)
        self.robot_title = tk.StringVar()
        self.wraps.add(ttk.Label(f, textvariable=self.robot_title, justify="left")).grid(
            row=0, column=0, columnspan=3, sticky="w", pady=(0, 4))
        f.columnconfigure(2, weight=1)
        self.robot_messages = MessageLine(f, lines=2, width=MESSAGE_WIDTH, follow=True)
        self.robot_fields: dict[str, Field] = {}
        for i, row in enumerate(ROBOT_ROWS):
            self.robot_fields[row.key] = self._field(f, 2 + 2 * i, row, self.robot_messages,
                                                     self._commit_robot, self._live_robot)
        n = 2 + 2 * len(ROBOT_ROWS)
        self.robot_messages.frame.grid(row=n, column=0, columnspan=3, sticky="we", pady=(2, 0))
        buttons = ttk.Frame(f)
        buttons.grid(row=n + 1, column=0, columnspan=3, sticky="w", pady=(2, 0))
        ttk.Button(buttons, text="show", command=self.show_model).pack(side="left", padx=(0, 4))
        self.own_values_button = ttk.Button(buttons, text="robot's values", command=self.robot_defaults)
        self.own_values_button.pack(side="left")
        self.robot_info = tk.StringVar()
        self.wraps.add(ttk.Label(f, textvariable=self.robot_info, foreground=INFO_COLOUR,
                                 justify="left")).grid(row=n + 2, column=0, columnspan=3, sticky="w", pady=(4, 0))
        # The legs, folded: one leg at a time when unfolded.
        self.legs_open = tk.BooleanVar(value=False)
        self.legs_button = ttk.Checkbutton(f, text="▸ legs: hips, feet, segments, joints, boxes",
                                           variable=self.legs_open, command=self._fold, style="Toolbutton")
        self.legs_button.grid(row=n + 3, column=0, columnspan=3, sticky="w", pady=(6, 0))
        legs = self.legs_frame = ttk.Frame(f, padding=(8, 2, 0, 0))
        legs.columnconfigure(0, weight=1)
        self.leg_var = tk.StringVar(value=LEGS[0])
        choose = ttk.Frame(legs)
        choose.grid(row=0, column=0, sticky="w")
        for leg in LEGS:
            ttk.Radiobutton(choose, text=leg, value=leg, variable=self.leg_var, command=self._show_leg,
                            style="Toolbutton").pack(side="left", padx=(0, 2))
        self.leg_geometry = tk.StringVar()
        self.wraps.add(ttk.Label(legs, textvariable=self.leg_geometry, justify="left"), indent=8).grid(
            row=1, column=0, sticky="w", pady=(2, 2))
        table = ttk.Frame(legs)
        table.grid(row=2, column=0, sticky="w")
        self.joint_cells: list[list[tk.StringVar]] = []
        for c, head in enumerate(("joint", "range °", "torque N·m", "speed rad/s")):
            ttk.Label(table, text=head, foreground=INFO_COLOUR).grid(row=0, column=c, sticky="w", padx=(0, 8))
        for r in range(3):
            cells = [tk.StringVar() for _ in range(4)]
            for c, var in enumerate(cells):
                ttk.Label(table, textvariable=var).grid(row=r + 1, column=c, sticky="w", padx=(0, 8))
            self.joint_cells.append(cells)
        self.leg_box = tk.StringVar()
        self.wraps.add(ttk.Label(legs, textvariable=self.leg_box, justify="left"), indent=8).grid(
            row=3, column=0, sticky="w", pady=(2, 0))
        self._legs_row = n + 4

    def _field(self, master, row: int, spec, messages, commit, live) -> Field:
        field = Field(master, spec.key, lambda text, k=spec.key: commit(k, text), messages,
                      lambda text, k=spec.key: live(k, text), width=12)
        field.label = f"Robot › {spec.label}"
        ttk.Label(master, text=spec.label).grid(row=row, column=0, sticky="w", padx=(0, 6))
        field.entry.grid(row=row, column=1, sticky="w", pady=1)
        ttk.Label(master, text=spec.unit).grid(row=row, column=2, sticky="w", padx=(3, 0))
        return field

    # The form shown ------------------------------------------------------------------------
    @property
    def is_robot(self) -> bool:
        return self.doc.model.robot is not None

    @property
    def fields(self) -> dict[str, Field]:
        """The fields of the form shown (the seed's or the robot's)."""
        return self.robot_fields if self.is_robot else self.seed_fields

    @property
    def messages(self) -> MessageLine:
        return self.robot_messages if self.is_robot else self.seed_messages

    # Document → form -------------------------------------------------------------------
    def _changed(self, changes) -> None:
        if "model" in changes or "loaded" in changes:
            self._show(self.doc.model)
        if {"model", "poses", "loaded"} & set(changes):
            self.hide_prompt()

    def _show(self, model: Model) -> None:
        kind = "robot" if model.robot is not None else "seed"
        if kind != self._kind:
            self._kind = kind
            (self.seed_frame if kind == "robot" else self.robot_frame).grid_remove()
            (self.robot_frame if kind == "robot" else self.seed_frame).grid(row=3, column=0, sticky="we")
        self._fill_selector(model)
        if kind == "seed":
            self._show_seed(model)
        else:
            self._show_robot(model)

    def _fill_selector(self, model: Model) -> None:
        path = rc.robot_file_path(model)
        if path is not None and str(path) not in self.files:
            self.files.insert(0, str(path))
        self._file_choices = {f"file: {Path(p).name}": p for p in self.files}
        self.selector.configure(values=[SEED_CHOICE, *library_ids(), *self._file_choices, FILE_CHOICE])
        self.robot_var.set(self.choice_of(model))
        self.selector_error.set("")
        self.selector_message.grid_remove()

    def choice_of(self, model: Model) -> str:
        """The selector's entry for the model's robot."""
        ref = rc.robot_ref(model)
        if ref == rc.SEED:
            return SEED_CHOICE
        path = rc.robot_file_path(model)
        if path is not None:
            return next((k for k, p in self._file_choices.items() if p == str(path)), f"file: {path.name}")
        return ref

    def _show_seed(self, model: Model) -> None:
        values = model_values(model)
        for f in MODEL_FIELDS:  # a field whose value did not change keeps what is typed in it
            text = f.show(values[f.key])
            if self.seed_fields[f.key].committed != text:
                self.seed_fields[f.key].set(text)
        m = model
        self.info_var.set(
            f"weight {m.weight:.1f} N · force limit ±{m.force_limit:.0f} N per component · CoM stands "
            f"{m.stand_height:.3f} m above the feet · nominal feet (body frame, m): "
            + ", ".join(f"{leg} ({f[0]:.2f}, {f[1]:.2f}, {f[2]:.2f})" for leg, f in zip(LEGS, m.nominal_feet)))

    def _robot_texts(self, model: Model) -> dict[str, str]:
        values = rc.robot_values(model)
        # An inertia entry of rounding noise (1e-17 kg·m² off a symmetric model) shows as 0.
        scale = max(abs(values[k]) for k in ("ixx", "iyy", "izz"))
        texts = {f.key: f.show(0.0 if f.key.startswith("i") and abs(values[f.key]) < 1e-12 * scale
                                else values[f.key]) for f in rc.ROBOT_FIELDS}
        texts.update({f.key: f.show(getattr(model, f.model_attr)) for f in SHARED_FIELDS})
        return texts

    def _show_robot(self, model: Model) -> None:
        for key, text in self._robot_texts(model).items():
            if self.robot_fields[key].committed != text:
                self.robot_fields[key].set(text)
        r = model.robot
        src = r.source or {}
        origin = ", ".join(str(src[k]) for k in ("model", "licence") if src.get(k))
        where = rc.robot_file_path(model)
        name = r.name or r.id
        if origin.startswith(name):  # "ANYbotics ANYmal C (MuJoCo Menagerie), BSD-3-Clause"
            name, origin = origin, ""
        self.robot_title.set(name + (f" · {origin}" if origin else "")
                             + (f"\nfile {where}" if where is not None else ""))
        own = rc.named_robot(model)
        changed = []
        if own is not None:
            mine, theirs = rc.robot_values(model), rc.robot_values(own)
            for f in rc.ROBOT_FIELDS:
                if mine[f.key] != theirs[f.key]:
                    changed.append(f"{f.label} {f.show(theirs[f.key])}")
        boxes = sorted(rc.overridden_boxes(model))
        self.robot_info.set(
            f"weight {model.weight:.1f} N · force limit ±{model.force_limit:.0f} N per component · "
            f"CoM {model.stand_height:.3f} m above the feet"
            + (f" · the robot's own: {', '.join(changed)}" if changed else " · the robot's own numbers")
            + (f" · kinematic boxes set in the scenario: {', '.join(boxes)}" if boxes else ""))
        self.own_values_button.state(["!disabled"] if changed else ["disabled"])
        self._show_leg()

    def _fold(self) -> None:
        """Show or hide the legs' details."""
        if self.legs_open.get():
            self.legs_frame.grid(row=self._legs_row, column=0, columnspan=3, sticky="we")
            self.legs_button.configure(text="▾ legs: hips, feet, segments, joints, boxes")
            self._show_leg()
        else:
            self.legs_frame.grid_remove()
            self.legs_button.configure(text="▸ legs: hips, feet, segments, joints, boxes")

    def _show_leg(self) -> None:
        model = self.doc.model
        if model.robot is None:
            return
        d = rc.leg_lines(model, self.leg_var.get())
        self.leg_geometry.set("\n".join(d["geometry"]))
        for cells, row in zip(self.joint_cells, d["joints"]):
            for var, text in zip(cells, row):
                var.set(text)
        self.leg_box.set("kinematic box " + "\n".join(d["box"]))

    # The selector ------------------------------------------------------------------------
    def choose(self, choice: str) -> bool:
        """Select the selector's entry ``choice`` (``SEED_CHOICE``, a library id, a file's
        entry or ``FILE_CHOICE``, which asks for the file): one undoable edit, then the offer
        to stand the start and goal at the new robot's height. False when nothing changed."""
        if choice == FILE_CHOICE:
            path = self.ask_file()
            if not path:
                self.robot_var.set(self.choice_of(self.doc.model))
                return False
            return self.choose_file(path)
        if choice in getattr(self, "_file_choices", {}):
            return self.choose_file(self._file_choices[choice])
        return self._set_robot(rc.SEED if choice == SEED_CHOICE else choice, None)

    def choose_file(self, path: str) -> bool:
        """The robot of the file at ``path``: named relative to the scenario's folder when
        the scenario has a file (the path is written so when it is saved)."""
        path = str(Path(path).resolve())
        if self.doc.path:
            folder = Path(self.doc.path).resolve().parent
            try:
                ref = Path(os.path.relpath(path, folder)).as_posix()
            except ValueError:
                ref, folder = path, None
            return self._set_robot(ref, folder)
        return self._set_robot(path, None)

    def _set_robot(self, ref: str, base_dir) -> bool:
        if not self.commit_all():
            self.robot_var.set(self.choice_of(self.doc.model))
            self._say("Fix the refused value first (see the message under it).")
            return False
        before = self.doc.model
        try:
            changed = self.doc.set_robot(ref, base_dir)
        except InputError as e:
            self.robot_var.set(self.choice_of(self.doc.model))
            self._say(f"Cannot use this robot: {e}")
            return False
        if changed and self.doc.model.robot is not before.robot:
            self.offer_stand_heights()
        return changed

    def _say(self, text: str) -> None:
        self.selector_error.set(text)
        self.selector_message.grid(row=1, column=0, sticky="we", pady=(0, 4))

    def offer_stand_heights(self) -> bool:
        """When the start or the goal is not at the robot's stand height: the offer to put
        both there (the prompt under the selector). True when it was offered."""
        target = self.doc.stand_heights()
        now = {"initial": self.doc.initial.position[2], "final": self.doc.final.position[2]}
        if all(abs(now[w] - target[w]) < 5e-4 for w in target):
            self.hide_prompt()
            return False
        name = rc.robot_label(self.doc.model)
        h = self.doc.model.stand_height
        self.prompt_var.set(f"{name} stands with its CoM {h:.3f} m above the ground; the start is at "
                            f"z = {now['initial']:.3f} m, the goal at z = {now['final']:.3f} m.")
        self.heights_button.configure(text=f"set both to {h:.3f} m" if self.doc.terrain.is_flat
                                      else "stand both on the ground")
        self.prompt.grid(row=2, column=0, sticky="we", pady=(0, 6))
        return True

    @property
    def prompt_shown(self) -> bool:
        return bool(self.prompt.winfo_manager())

    def set_stand_heights(self) -> None:
        """The offer taken: the start and the goal at the robot's height (one undo step)."""
        self.hide_prompt()
        self.doc.set_stand_heights()

    def hide_prompt(self) -> None:
        self.prompt.grid_remove()

    # Form → document -------------------------------------------------------------------
    def _model_with(self, key: str, text: str) -> Model:
        """The document's model with one field changed (the others keep their full values)."""
        field = next(f for f in MODEL_FIELDS if f.key == key)
        values = model_values(self.doc.model)
        values[key] = field.parse(text)
        return model_from_values(values)

    def _commit(self, key: str, text: str) -> str | None:
        try:
            model = self._model_with(key, text)
        except InputError as e:
            return str(e)
        label = next(f.label for f in MODEL_FIELDS if f.key == key)
        self.doc.set_model(model, label)
        return None

    def _live(self, key: str, text: str) -> None:
        try:
            model = self._model_with(key, text)
        except InputError:
            model = self.doc.model
        self.on_preview(model)

    def _robot_model_with(self, key: str, text: str) -> Model:
        spec = next(f for f in ROBOT_ROWS if f.key == key)
        value = spec.parse(text)
        if spec in rc.ROBOT_FIELDS:
            return rc.model_with_robot_value(self.doc.model, key, value)
        return self.doc.model.replace(**{spec.model_attr: value})

    def _commit_robot(self, key: str, text: str) -> str | None:
        try:
            model = self._robot_model_with(key, text)
        except InputError as e:
            return str(e)
        self.doc.set_model(model, next(f.label for f in ROBOT_ROWS if f.key == key))
        return None

    def _live_robot(self, key: str, text: str) -> None:
        try:
            model = self._robot_model_with(key, text)
        except InputError:
            model = self.doc.model
        self.on_preview(model)

    def commit_all(self) -> bool:
        return commit_fields(self.fields.values())

    def adjust_inertia(self) -> None:
        """"adjust I": the inertia of a uniform box of the current mass and size (the seed's)."""
        if self.is_robot:
            return
        if self.commit_all():
            self.doc.set_model(self.doc.model.with_box_inertia(), "adjust I")

    def default_model(self) -> None:
        self.doc.set_model(Model(), "default model")

    def robot_defaults(self) -> None:
        """The robot's own numbers again (its overrides dropped, the shared fields kept)."""
        if self.is_robot:
            self.doc.set_model(rc.model_without_overrides(self.doc.model), "robot's values")

    def show_model(self) -> None:
        """A window listing the model (nominal feet, kinematic boxes, force limit)."""
        self.commit_all()
        m = self.doc.model
        top = tk.Toplevel(self.frame)
        top.title("Robot model")
        text = tk.Text(top, width=72, height=22, font=("TkFixedFont", 10))
        text.pack(fill="both", expand=True)
        inertia = "\n".join("    [" + ", ".join(f"{v:11.6f}" for v in row) + "]" for row in m.inertia)
        lines = [f"robot {rc.robot_label(m)}" if m.robot is not None else "robot seed (the original box)",
                 f"mass {m.mass:g} kg, gravity {m.gravity:g} m/s², friction μ {m.friction:g}",
                 f"body size {m.body_size[0]:g} × {m.body_size[1]:g} × {m.body_size[2]:g} m, "
                 f"leg height {m.leg_height:g} m (CoM {m.stand_height:g} m above the feet)"
                 if m.robot is None else f"stand height {m.stand_height:g} m (CoM above the feet)",
                 "inertia (body frame, kg·m²):", inertia,
                 "nominal feet relative to the CoM (body frame, m) and kinematic boxes:"]
        for leg, f, lo, hi in zip(LEGS, m.nominal_feet, m.foot_lower, m.foot_upper):
            lines.append(f"  {leg}: ({f[0]:6.3f}, {f[1]:6.3f}, {f[2]:6.3f})   box x [{lo[0]:.3f}, {hi[0]:.3f}]"
                         f" y [{lo[1]:.3f}, {hi[1]:.3f}] z [{lo[2]:.3f}, {hi[2]:.3f}]")
        if m.robot is not None:
            lines.append(f"kinematic boxes: {rc.BOX_RULE}")
        lines.append(f"force limit ±{m.force_limit:.1f} N per component ({m.force_limit_factor:g} m g)")
        text.insert("1.0", "\n".join(lines))
        text.configure(state="disabled")
        ttk.Button(top, text="close", command=top.destroy).pack(pady=4)
        self.model_window = top
