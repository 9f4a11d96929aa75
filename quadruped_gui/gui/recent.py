"""Recently used files, kept in a small JSON file in the user's configuration folder
(display-free).

The folder is ``$QUADRUPED_GUI_CONFIG_DIR`` when set (the tests point it at a
temporary folder), else ``$XDG_CONFIG_HOME/quadruped-gui``, else
``~/.config/quadruped-gui``. The file is written atomically; an unreadable or
malformed one counts as empty (it only remembers conveniences).
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from ..files.scenario import write_json_atomic

log = logging.getLogger(__name__)

MAX_RECENT = 8
FORMAT = "quadruped-gui/recent@1"


def config_dir() -> Path:
    env = os.environ.get("QUADRUPED_GUI_CONFIG_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "quadruped-gui"


class RecentFiles:
    """The list (newest first) of files opened or saved, of two kinds: "scenario", "result"."""

    def __init__(self, path: str | os.PathLike | None = None):
        self.path = Path(path) if path is not None else config_dir() / "recent.json"

    def items(self) -> list[tuple[str, str]]:
        """[(kind, path)], newest first."""
        try:
            d = json.loads(self.path.read_text(encoding="utf-8"))
            rows = d.get("files", []) if isinstance(d, dict) else []
            return [(r["kind"], r["path"]) for r in rows
                    if isinstance(r, dict) and r.get("kind") in ("scenario", "result")
                    and isinstance(r.get("path"), str)][:MAX_RECENT]
        except (OSError, ValueError, KeyError, TypeError):
            return []

    def add(self, path: str, kind: str = "scenario") -> None:
        path = str(Path(path).resolve())
        rows = [(k, p) for k, p in self.items() if p != path]
        self._write([(kind, path)] + rows)

    def remove(self, path: str) -> None:
        self._write([(k, p) for k, p in self.items() if p != str(path)])

    def _write(self, rows) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            write_json_atomic(self.path, {"format": FORMAT,
                                          "files": [{"kind": k, "path": p} for k, p in rows[:MAX_RECENT]]})
        except OSError as e:  # a read-only home must not stop the window
            log.warning("cannot write the recent files list %s: %s", self.path, e)
