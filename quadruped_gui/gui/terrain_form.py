"""The Terrain tab: the ground's features listed, one of them edited in fields with
units, the edge smoothing, and the buttons that add a feature of any kind, duplicate,
delete and reorder them, or lay a preset sized to the robot. Every accepted value is one
undoable edit of the document (``Document.set_terrain``), which puts the plan out of date.

A refused value's message shows under its field, in the words of the file reader
(``terrain.features[1].size: expected two positive numbers …``): the field's text is
checked by ``terrain.format``'s own code (``terrain_edit.with_part``).
"""

from __future__ import annotations

import tkinter as tk
from tkinter import ttk

from ..terrain import KINDS, Terrain
from .document import Document
from .terrain_edit import (PRESETS, added, deleted, describe, duplicated, feature_path, field_parts, new_feature,
                           part_text, preset, reordered, with_part, with_smoothing)
from .widgets import INFO_COLOUR, Field, MessageLine, Tooltip, commit_fields

LIST_ROWS = 5
NOTE = ("World frame, angles from +x. Overlapping heights add; no foot stands in a gap. A preset, sized to "
        "the robot, replaces the features (Edit › Undo brings them back).")


class TerrainForm:
    """In ``self.frame``: ``self.listbox`` (one line per feature), the add / duplicate /
    delete / up / down buttons, the presets, the selected feature's ``self.fields``
    (keyed ``(file key, index)``, index 0 / 1 for an [x, y] pair, None for a number) and
    ``self.smoothing`` (the edge smoothing)."""

    def __init__(self, parent, doc: Document):
        self.doc = doc
        self.frame = ttk.Frame(parent, padding=6)
        self.frame.columnconfigure(0, weight=1)
        self.selected: int | None = None
        self.messages = MessageLine(self.frame, lines=2, width=420, follow=True)

        top = ttk.Frame(self.frame)
        top.grid(row=0, column=0, sticky="we")
        ttk.Label(top, text="features", style="Head.TLabel").pack(side="left")
        ttk.Label(top, text="m").pack(side="right")
        self.smoothing = Field(top, "edge_smoothing", self._commit_smoothing, self.messages, width=6)
        self.smoothing.label = "Terrain › edge smoothing"
        self.smoothing.entry.pack(side="right", padx=(2, 2))
        ttk.Label(top, text="edge smoothing").pack(side="right")
        Tooltip(self.smoothing.entry, "The width over which every edge (a step, a ramp's ends, a gap's rim) "
                                      "is blended, so that the optimiser sees a smooth surface")

        lf = ttk.Frame(self.frame)
        lf.grid(row=1, column=0, sticky="we", pady=(2, 0))
        lf.columnconfigure(0, weight=1)
        self.listbox = tk.Listbox(lf, height=LIST_ROWS, exportselection=False, activestyle="none",
                                  font=("TkDefaultFont", 9))
        self.listbox.grid(row=0, column=0, sticky="we")
        sb = ttk.Scrollbar(lf, orient="vertical", command=self.listbox.yview)
        sb.grid(row=0, column=1, sticky="ns")
        self.listbox.configure(yscrollcommand=sb.set)
        self.listbox.bind("<<ListboxSelect>>", lambda e: self._list_clicked())

        row = ttk.Frame(self.frame)
        row.grid(row=2, column=0, sticky="we", pady=(3, 0))
        self.kind_var = tk.StringVar(value="box")
        self.kind_box = ttk.Combobox(row, textvariable=self.kind_var, values=list(KINDS), width=6, state="readonly")
        self.kind_box.pack(side="left")
        self.add_button = ttk.Button(row, text="add", style="Small.TButton", width=4, command=self.add)
        self.add_button.pack(side="left", padx=(2, 6))
        Tooltip(self.add_button, "Add a feature of the kind chosen, sized to the robot, ahead of the start")
        self.buttons = {}
        updown = ttk.Frame(lf)  # beside the list
        updown.grid(row=0, column=2, sticky="n", padx=(3, 0))
        for name, text, tip in (("duplicate", "duplicate", "A copy of the selected feature, after it in the list"),
                                ("delete", "delete", "Delete the selected feature"),
                                ("up", "↑", "Move the selected feature up the list"),
                                ("down", "↓", "Move the selected feature down the list")):
            b = ttk.Button(row if len(text) > 1 else updown, text=text, style="Small.TButton",
                           width=len(text) - 1 if len(text) > 1 else 2, command=getattr(self, name))
            b.pack(side="left" if len(text) > 1 else "top", padx=(0, 2), pady=(0, 2))
            Tooltip(b, tip)
            self.buttons[name] = b

        row = ttk.Frame(self.frame)
        row.grid(row=3, column=0, sticky="we", pady=(3, 0))
        ttk.Label(row, text="preset").pack(side="left", padx=(0, 3))
        self.preset_var = tk.StringVar(value=PRESETS[0])
        ttk.Combobox(row, textvariable=self.preset_var, values=list(PRESETS), width=16,
                     state="readonly").pack(side="left")
        self.preset_button = ttk.Button(row, text="lay", style="Small.TButton", width=4, command=self.apply_preset)
        self.preset_button.pack(side="left", padx=(2, 4))
        Tooltip(self.preset_button, "Replace the features with the preset, sized to this robot's leg height "
                                    "and body length, from the start toward the goal")
        self.clear_button = ttk.Button(row, text="flat", style="Small.TButton", width=5, command=self.clear)
        self.clear_button.pack(side="left")
        Tooltip(self.clear_button, "Delete every feature: flat ground at z = 0")

        self.title_var = tk.StringVar()
        ttk.Label(self.frame, textvariable=self.title_var, style="Head.TLabel").grid(
            row=4, column=0, sticky="w", pady=(6, 0))
        self.form = ttk.Frame(self.frame)  # the selected feature's fields: rows 0, 2, 4, …
        self.form.grid(row=5, column=0, sticky="we")
        self.messages.frame.grid(row=6, column=0, sticky="we", pady=(2, 0))
        self.note = ttk.Label(self.frame, text=NOTE, foreground=INFO_COLOUR, wraplength=420, justify="left")
        self.note.grid(row=7, column=0, sticky="w", pady=(4, 0))
        self.frame.bind("<Configure>", lambda e: self.note.configure(wraplength=min(420, max(e.width - 16, 200))),
                        add="+")
        self.fields: dict[tuple, Field] = {}
        self._form_for: tuple | None = None  # (index, kind) the fields are built for
        doc.subscribe(self._changed)
        self._show()

    # Document → form -------------------------------------------------------------------
    def _changed(self, changes) -> None:
        if "terrain" in changes or "loaded" in changes:
            self._show()

    def _show(self) -> None:
        terrain = self.doc.terrain
        n = len(terrain.features)
        if self.selected is not None and self.selected >= n:
            self.selected = n - 1 if n else None
        if self.selected is None and n:
            self.selected = 0
        self.listbox.delete(0, "end")
        for i, f in enumerate(terrain.features):
            self.listbox.insert("end", describe(i, f))
        if self.selected is not None:
            self.listbox.selection_set(self.selected)
            self.listbox.see(self.selected)
        text = f"{terrain.edge_smoothing:g}"
        if self.smoothing.committed != text:
            self.smoothing.set(text)
        self._show_fields()
        for name in ("duplicate", "delete", "up", "down"):
            ok = self.selected is not None and not (name == "up" and self.selected == 0) \
                and not (name == "down" and self.selected == n - 1)
            self.buttons[name].state(["!disabled"] if ok else ["disabled"])
        self.clear_button.state(["!disabled"] if n else ["disabled"])

    def _show_fields(self) -> None:
        terrain = self.doc.terrain
        i = self.selected
        f = terrain.features[i] if i is not None else None
        want = (i, f.kind) if f is not None else None
        if want != self._form_for:
            self._build_fields(f)
            self._form_for = want
        if f is None:
            self.title_var.set("no features: flat ground at z = 0 (add one, or lay a preset)")
            return
        self.title_var.set(f"{feature_path(i)}: {f.kind}")
        for (key, index), field in self.fields.items():
            text = part_text(f, key, index)
            if field.committed != text:
                field.set(text)

    def _build_fields(self, feature) -> None:
        for field in self.fields.values():
            self.messages.set(field, "")
        for w in self.form.winfo_children():
            w.destroy()
        self.fields = {}
        if feature is None:
            return
        row = 0
        by_key: dict[str, list] = {}
        for key, index, label, unit in field_parts(feature.kind):
            by_key.setdefault(key, []).append((index, label, unit))
        for key, parts in by_key.items():
            spec = next(f for f in type(feature).FIELDS if f.key == key)
            ttk.Label(self.form, text=spec.label).grid(row=row, column=0, sticky="w", padx=(0, 6))
            for col, (index, label, unit) in enumerate(parts):
                field = Field(self.form, key if index is None else f"{key}.{'xy'[index]}",
                              lambda text, k=key, j=index: self._commit(k, j, text), self.messages, width=7)
                field.label = f"Terrain › {label}"
                if index is not None:
                    ttk.Label(self.form, text="xy"[index]).grid(row=row, column=1 + 2 * col, sticky="e", padx=(4, 1))
                field.entry.grid(row=row, column=2 + 2 * col, sticky="w", pady=1)
                self.fields[(key, index)] = field
            ttk.Label(self.form, text=parts[0][2]).grid(row=row, column=5, sticky="w", padx=(3, 0))
            row += 2

    # Form → document -------------------------------------------------------------------
    def _commit(self, key: str, index: int | None, text: str) -> str | None:
        i = self.selected
        if i is None:
            return None
        try:
            terrain = with_part(self.doc.terrain, i, key, index, text)
        except Exception as e:  # InputError: the file reader's message
            return str(e)
        self.doc.set_terrain(terrain, f"terrain feature {i + 1} {key}")
        return None

    def _commit_smoothing(self, text: str) -> str | None:
        try:
            terrain = with_smoothing(self.doc.terrain, text)
        except Exception as e:
            return str(e)
        self.doc.set_terrain(terrain, "terrain edge smoothing")
        return None

    def commit_all(self) -> bool:
        return commit_fields([self.smoothing, *self.fields.values()])

    def _where(self) -> tuple:
        return self.doc.initial.position[:2], self.doc.final.position[:2]

    def select(self, i: int | None) -> None:
        """Show feature ``i``'s fields (the fields typed in are applied first)."""
        self.commit_all()
        n = len(self.doc.terrain.features)
        self.selected = None if i is None or not n else max(0, min(int(i), n - 1))
        self._show()

    def _list_clicked(self) -> None:
        sel = self.listbox.curselection()
        if sel:
            self.select(sel[0])

    def add(self, kind: str | None = None) -> None:
        """A feature of ``kind`` (the chosen one) at the end of the list, selected."""
        kind = kind or self.kind_var.get()
        self.commit_all()
        feature = new_feature(kind, self.doc.model, *self._where())
        self.selected = len(self.doc.terrain.features)
        if not self.doc.set_terrain(added(self.doc.terrain, feature), f"add {kind}"):
            self._show()

    def duplicate(self) -> None:
        if self.selected is None:
            return
        i = self.selected
        self.selected = i + 1
        self.doc.set_terrain(duplicated(self.doc.terrain, i), f"duplicate feature {i + 1}")

    def delete(self) -> None:
        if self.selected is None:
            return
        i = self.selected
        self.doc.set_terrain(deleted(self.doc.terrain, i), f"delete feature {i + 1}")

    def _move(self, step: int) -> None:
        i = self.selected
        if i is None or not 0 <= i + step < len(self.doc.terrain.features):
            return
        self.selected = i + step
        self.doc.set_terrain(reordered(self.doc.terrain, i, i + step), f"move feature {i + 1} {'up' if step < 0 else 'down'}")

    def up(self) -> None:
        self._move(-1)

    def down(self) -> None:
        self._move(1)

    def apply_preset(self, name: str | None = None) -> None:
        name = name or self.preset_var.get()
        self.commit_all()
        feats = preset(name, self.doc.model, *self._where())
        self.selected = 0
        self.doc.set_terrain(Terrain(self.doc.terrain.edge_smoothing, feats), f"terrain preset {name}")

    def clear(self) -> None:
        self.selected = None
        self.doc.set_terrain(Terrain(self.doc.terrain.edge_smoothing), "flat ground")
