"""The model form: one entry per row of ``model_fields.MODEL_FIELDS``, "adjust I",
"show" and "default". Every accepted value is one undoable edit of the document."""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk
from typing import Callable

from ..errors import InputError
from ..model.fields import MODEL_FIELDS, model_from_values, model_values
from ..srbd import LEGS, Model
from .document import Document
from .widgets import INFO_COLOUR, Field, MessageLine, commit_fields


class ModelForm:
    """In ``self.frame``. ``on_preview(model)`` runs while a value is typed (a valid
    model, or the document's when the text is not valid yet)."""

    def __init__(self, parent, doc: Document, on_preview: Callable[[Model], None] | None = None):
        self.doc = doc
        self.on_preview = on_preview or (lambda model: None)
        self.frame = ttk.Frame(parent, padding=6)
        # A refused value's message shows under its field (the rows are 0, 2, 4, …).
        self.messages = MessageLine(self.frame, lines=2, width=420, follow=True)
        self.fields: dict[str, Field] = {}
        for i, f in enumerate(MODEL_FIELDS):
            row = 2 * i
            field = Field(self.frame, f.key, lambda text, k=f.key: self._commit(k, text), self.messages,
                          lambda text, k=f.key: self._live(k, text), width=12)
            field.label = f"Robot › {f.label}"
            ttk.Label(self.frame, text=f.label).grid(row=row, column=0, sticky="w", padx=(0, 6))
            field.entry.grid(row=row, column=1, sticky="w", pady=1)
            ttk.Label(self.frame, text=f.unit).grid(row=row, column=2, sticky="w", padx=(3, 0))
            self.fields[f.key] = field
        n = 2 * len(MODEL_FIELDS)
        self.messages.frame.grid(row=n, column=0, columnspan=3, sticky="we", pady=(2, 0))
        buttons = ttk.Frame(self.frame)
        buttons.grid(row=n + 1, column=0, columnspan=3, sticky="w", pady=(2, 0))
        self.adjust_button = ttk.Button(buttons, text="adjust I", command=self.adjust_inertia)
        self.adjust_button.pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="show", command=self.show_model).pack(side="left", padx=(0, 4))
        ttk.Button(buttons, text="default", command=self.default_model).pack(side="left")
        self.info_var = tk.StringVar()
        ttk.Label(self.frame, textvariable=self.info_var, foreground=INFO_COLOUR, wraplength=420,
                  justify="left").grid(row=n + 2, column=0, columnspan=3, sticky="w", pady=(4, 0))
        self.model_window = None
        doc.subscribe(self._changed)
        self._show(doc.model)

    # Document → form -------------------------------------------------------------------
    def _changed(self, changes) -> None:
        if "model" in changes:
            self._show(self.doc.model)

    def _show(self, model: Model) -> None:
        values = model_values(model)
        for f in MODEL_FIELDS:  # a field whose value did not change keeps what is typed in it
            text = f.show(values[f.key])
            if self.fields[f.key].committed != text:
                self.fields[f.key].set(text)
        m = model
        self.info_var.set(
            f"weight {m.weight:.1f} N · force limit ±{m.force_limit:.0f} N per component · CoM stands "
            f"{m.stand_height:.3f} m above the feet · nominal feet (body frame, m): "
            + ", ".join(f"{leg} ({f[0]:.2f}, {f[1]:.2f}, {f[2]:.2f})" for leg, f in zip(LEGS, m.nominal_feet)))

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

    def commit_all(self) -> bool:
        return commit_fields(self.fields.values())

    def adjust_inertia(self) -> None:
        """"adjust I": the inertia of a uniform box of the current mass and size."""
        if self.commit_all():
            self.doc.set_model(self.doc.model.with_box_inertia(), "adjust I")

    def default_model(self) -> None:
        self.doc.set_model(Model(), "default model")

    def show_model(self) -> None:
        """A window listing the model (nominal feet, kinematic boxes, force limit)."""
        self.commit_all()
        m = self.doc.model
        top = tk.Toplevel(self.frame)
        top.title("Robot model")
        text = tk.Text(top, width=72, height=22, font=("TkFixedFont", 10))
        text.pack(fill="both", expand=True)
        inertia = "\n".join("    [" + ", ".join(f"{v:11.6f}" for v in row) + "]" for row in m.inertia)
        lines = [f"mass {m.mass:g} kg, gravity {m.gravity:g} m/s², friction μ {m.friction:g}",
                 f"body size {m.body_size[0]:g} × {m.body_size[1]:g} × {m.body_size[2]:g} m, "
                 f"leg height {m.leg_height:g} m (CoM {m.stand_height:g} m above the feet)",
                 "inertia (body frame, kg·m²):", inertia,
                 "nominal feet relative to the CoM (body frame, m) and kinematic boxes:"]
        for leg, f, lo, hi in zip(LEGS, m.nominal_feet, m.foot_lower, m.foot_upper):
            lines.append(f"  {leg}: ({f[0]:6.3f}, {f[1]:6.3f}, {f[2]:6.3f})   box x [{lo[0]:.3f}, {hi[0]:.3f}]"
                         f" y [{lo[1]:.3f}, {hi[1]:.3f}] z [{lo[2]:.3f}, {hi[2]:.3f}]")
        lines.append(f"force limit ±{m.force_limit:.1f} N per component ({m.force_limit_factor:g} m g)")
        text.insert("1.0", "\n".join(lines))
        text.configure(state="disabled")
        ttk.Button(top, text="close", command=top.destroy).pack(pady=4)
        self.model_window = top
