"""Reach checks in the motion form: whether the legs can stand at the start and goal.

While a pose is typed (on every keystroke) and after every edit of the poses or the
model, ``reach.reach_problems`` is asked (the same
check ``solve`` runs before solving, so the messages are the command line's); each
problem is shown in a box right under the pose fields, and the field it names turns pink:
``initial.position`` / ``final.position`` mark the CoM height (z) entry,
``….euler_zyx_deg`` the two tilt entries (about y and x).  A fixed problem clears at
the next edit.  START asks ``problems()`` too and refuses with the message.
"""

from __future__ import annotations

import logging
from dataclasses import replace

from ..schedule.reach import reach_problems
from .document import Document
from .motion_form import MotionForm
from .widgets import MessageLine

log = logging.getLogger(__name__)

#: File key of a reach problem → the motion form's fields it marks.
FIELDS_OF_KEY = {
    "initial.position": ("initial.pz",),
    "initial.euler_zyx_deg": ("initial.ey", "initial.ex"),
    "final.position": ("final.pz",),
    "final.euler_zyx_deg": ("final.ey", "final.ex"),
}


class ReachMarks:
    """Shows the reach problems of the document's scenario on ``form`` (its own message
    box, placed under the poses at ``form.frame`` row ``row``)."""

    def __init__(self, doc: Document, form: MotionForm, row: int = 2):
        self.doc, self.form = doc, form
        self.messages = MessageLine(form.frame, lines=4, width=420)
        # Right under the pose fields; the form's own message box goes below it.
        form.messages.frame.grid_configure(row=row + 1)
        self.messages.frame.grid(row=row, column=0, sticky="we", pady=(2, 0))
        self.current: list[tuple[str, str]] = []
        self._job = None
        doc.subscribe(self._changed)
        # While a pose is typed (the form's preview), check the pose as typed.
        preview = form.on_preview
        form.on_preview = lambda which, pose: (preview(which, pose), self.typed(which, pose))
        self.refresh()

    def typed(self, which: str, pose) -> None:
        """A pose being typed (not committed yet): show its problems at once."""
        try:
            self.show(reach_problems(replace(self.doc.scenario(), **{which: pose})))
        except Exception:
            log.exception("reach check failed")

    def _changed(self, changes) -> None:
        if {"poses", "model", "loaded"} & changes:
            # After idle: a field that was just committed clears its own mark after
            # notifying the document, so the marks go on once it is done.
            if self._job is None:
                try:
                    self._job = self.form.frame.after_idle(self._idle)
                except Exception:  # the window is closing
                    self._job = None

    def _idle(self) -> None:
        self._job = None
        try:
            self.refresh()
        except Exception:
            log.exception("reach check failed")

    def problems(self) -> list[tuple[str, str]]:
        """The reach problems of the scenario as it stands: (file key, message) pairs."""
        return reach_problems(self.doc.scenario())

    def refresh(self) -> list[tuple[str, str]]:
        """Check the document's scenario now and show the result; returns the problems."""
        problems = self.problems()
        self.show(problems)
        return problems

    def show(self, problems: list[tuple[str, str]]) -> None:
        """Show ``problems`` ((file key, message) pairs) and mark their fields."""
        self.current = problems
        self.messages.clear()
        marked = set()
        for key, message in problems:
            self.messages.set(key, message)
            marked.update(FIELDS_OF_KEY.get(key, ()))
        for fields in FIELDS_OF_KEY.values():
            for name in fields:
                field = self.form.fields[name]
                if name in marked:
                    field.entry.state(["invalid"])
                elif not field.error:  # the field's own error keeps its mark
                    field.entry.state(["!invalid"])

    def message_for(self, key: str) -> str:
        """The message shown for a file key ("" when none)."""
        return dict(self.current).get(key, "")

    def marked(self, name: str) -> bool:
        """Whether the form's field ``name`` (e.g. "initial.pz") is marked."""
        return self.form.fields[name].entry.instate(["invalid"])
