"""Atomic file output for any writer (CSV, images, GIFs): the file at ``path`` is either
the old one or the complete new one, with normal permissions (0666 minus the umask).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, write: Callable[[str], None], mode: int | None = None) -> None:
    """Call ``write(tmp_path)`` to write a temporary file next to ``path``, then move it
    into place. The temporary file is removed when ``write`` fails. ``mode``: the
    file's permissions (default 0666 minus the umask)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask() if mode is None else mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_text_atomic(path: str | os.PathLike, text: str, mode: int | None = None) -> None:
    """Write ``text`` (UTF-8) atomically (``mode`` as in ``write_atomic``)."""
    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
    write_atomic(path, write, mode)


def check_output_path(path: str | os.PathLike, option: str, suffixes: tuple[str, ...] | None = None) -> str:
    """The lower-case suffix of an output path (``".png"``), after checking that it is
    one of ``suffixes`` (any when None) and that its folder exists; else ``InputError``
    naming ``option``."""
    from ..errors import InputError

    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_dir():
        raise InputError(f"{option}: {str(path)!r} is a folder; give a file name")
    if suffixes is not None and suffix not in suffixes:
        raise InputError(f"{option}: {str(path)!r} has an unknown extension "
                         f"{suffix or '(none)'}; expected one of {', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option}: folder {str(parent)!r} does not exist")
    return suffix
