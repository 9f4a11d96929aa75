"""Recovery files: each window's unsaved edits, kept where a kill cannot lose them
(display-free).

The folder is ``$QUADRUPED_GUI_STATE_DIR`` when set (the tests point it at a temporary
folder), else ``$XDG_STATE_HOME/quadruped-gui``, else ``~/.local/state/quadruped-gui``.
Each window keeps one file, ``recovery-<pid>-<n>.json``, written atomically (mode
0644) while its scenario has unsaved changes and removed once it has none (saved,
or the window closed by the user)::

    {"format": "quadruped-gui/recovery@1", "pid": 1234, "written": 1718000000.0,
     "file": "/home/me/walk.json" or null, "scenario": {... the edited scenario ...}}

A file whose process is gone was left by a window that was killed (or crashed):
``left_over()`` lists those, newest first, for the next start to offer.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..files.atomic import write_text_atomic
from ..files.scenario import Scenario, scenario_from_dict

log = logging.getLogger(__name__)

FORMAT = "quadruped-gui/recovery@1"
MODE = 0o644
PREFIX = "recovery-"
_WINDOWS = itertools.count(1)


def state_dir() -> Path:
    env = os.environ.get("QUADRUPED_GUI_STATE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return Path(base) / "quadruped-gui"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process holds that number now
        return True
    except OSError:
        return False
    return True


@dataclass
class Recovered:
    """A recovery file left by a window whose process is gone."""

    path: Path  # the recovery file
    scenario: Scenario  # the edits it kept
    file: str | None  # the scenario's own file (None: untitled)
    written: float  # when (seconds since the epoch)

    def discard(self) -> None:
        _remove(self.path)


def read(path: Path) -> Recovered:
    """The recovery file at ``path``; ``InputError`` when it is not one."""
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: not readable ({e})") from e
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise InputError(f"{path}: not a {FORMAT} file")
    file = d.get("file")
    return Recovered(path, scenario_from_dict(d.get("scenario")), file if isinstance(file, str) else None,
                     float(d.get("written") or path.stat().st_mtime))


def left_over(directory: str | os.PathLike | None = None) -> list[Recovered]:
    """The recovery files whose window's process is gone, newest first. A file that
    cannot be read is left where it is (and said in the log), never offered."""
    folder = Path(directory) if directory is not None else state_dir()
    found = []
    for p in folder.glob(f"{PREFIX}*.json"):
        try:
            pid = int(p.stem[len(PREFIX):].split("-")[0])
        except ValueError:
            continue
        if _alive(pid):
            continue
        try:
            found.append(read(p))
        except (InputError, OSError, TypeError, ValueError) as e:
            log.warning("ignoring the recovery file %s: %s", p, e)
    return sorted(found, key=lambda r: r.written, reverse=True)


class RecoveryFile:
    """One window's recovery file: ``keep`` writes it, ``remove`` removes it."""

    def __init__(self, directory: str | os.PathLike | None = None):
        folder = Path(directory) if directory is not None else state_dir()
        self.path = folder / f"{PREFIX}{os.getpid()}-{next(_WINDOWS)}.json"
        self._warned = False

    def keep(self, scenario_dict: dict, file: str | None) -> bool:
        """Write the edits (atomically, 0644); False (said once in the log) when it cannot."""
        data = {"format": FORMAT, "pid": os.getpid(), "written": time.time(),
                "file": str(Path(file).resolve()) if file else None, "scenario": scenario_dict}
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self.path, json.dumps(data, indent=1, allow_nan=False) + "\n", MODE)
            return True
        except (OSError, ValueError) as e:
            if not self._warned:
                log.warning("cannot write the recovery file %s: %s", self.path, e)
                self._warned = True
            return False

    def remove(self) -> None:
        _remove(self.path)

    @property
    def exists(self) -> bool:
        return self.path.exists()


def _remove(path: Path) -> None:
    """Remove a recovery file; one already gone is fine, another failure is logged."""
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError as e:
        log.warning("cannot remove the recovery file %s: %s", path, e)
