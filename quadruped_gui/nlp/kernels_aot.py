"""The compiled kernels ahead of time: ``kernels``' functions compiled once into an extension
module (numba's ``pycc``), which a process then imports in under a millisecond without
importing numba (docs/decisions/maths-once.md).

The module is built on first use into a cache folder (``cache_dir``), named by a key of
everything its code depends on (``key``: the sources of ``kernels``, ``srbd`` and ``sparse``,
whose layout constants the kernels take, numba's and Python's versions, the machine), by a
child process (``python -m quadruped_gui.nlp.kernels_build FOLDER``: building jits the
kernels' helpers in that process's copy of ``kernels``), written to a temporary folder and renamed
into place, one build at a time (a lock file).  Building needs numba and a C compiler
and takes about half a minute; where it fails, ``kernels`` compiles them just in time as
before (numba's import and cache, about a second a process).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import logging
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

log = logging.getLogger(__name__)

#: the environment variable naming the cache folder (default: the user's cache)
CACHE_ENV = "QUADRUPED_GUI_KERNEL_CACHE"
MODULE = "_quadruped_gui_kernels"
_A1, _A2, _A3, _A4, _A5 = "f8[::1]", "f8[:, ::1]", "f8[:, :, ::1]", "f8[:, :, :, ::1]", "f8[:, :, :, :, ::1]"
_PLAN = "i8[:, ::1]"
#: each exported kernel's signature (the types its callers pass: C-contiguous arrays)
SIGNATURES = {
    "dynamics_values": f"void({_A2}, {_A2}, f8, f8, f8, {_A2}, {_A2}, {_A1})",
    "dynamics_jacobian": f"void({_A2}, {_A2}, f8, f8, {_A2}, {_A2}, {_PLAN}, {_A1})",
    "dynamics_hessian": f"void({_A2}, {_A2}, {_A1}, f8, {_A2}, {_A2}, {_PLAN}, {_A1})",
    "accurate_values": f"void({_A2}, {_A2}, {_A2}, f8, f8, f8, {_A2}, {_A2}, {_A1})",
    "accurate_jacobian": f"void({_A2}, {_A2}, {_A2}, f8, f8, f8, {_A2}, {_A2}, {_PLAN}, {_A1})",
    "accurate_hessian": f"void({_A2}, {_A2}, {_A2}, {_A1}, f8, f8, {_A2}, {_A2}, {_PLAN}, {_A1})",
    "kinematics_values": f"void({_A2}, {_A1})",
    "kinematics_jacobian": f"void({_A2}, {_PLAN}, {_A1})",
    "kinematics_hessian": f"void({_A2}, {_A1}, {_PLAN}, {_A1})",
    "terms_evaluate": (f"void({_A1}, {_A1}, {_A1}, {_A1}, {_A1}, {_A1}, {_A1}, {_A1}, b1[::1], f8, f8, "
                       f"{_A1}, {_A2}, {_A3}, {_A4})"),
    "frame_from": f"void({_A2}, {_A3}, {_A4}, {_A3}, {_A4}, {_A5})",
}
#: the sources the kernels' code depends on (their layout constants included)
_SOURCES = ("kernels.py", "../srbd.py", "sparse.py", "kernels_aot.py", "kernels_build.py")
#: seconds a build may take before it is given up
BUILD_TIMEOUT = 600


def cache_dir() -> Path:
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "quadruped-gui" / "kernels"


@functools.lru_cache(maxsize=None)
def key() -> str:
    """A hash of what the compiled module depends on."""
    from importlib.metadata import PackageNotFoundError, version
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    try:
        numba_version = version("numba")
    except PackageNotFoundError:
        numba_version = "none"
    h.update(f"{numba_version}|{sys.version}|{platform.machine()}|{platform.system()}".encode())
    return h.hexdigest()[:20]


def _folder() -> Path:
    return cache_dir() / key()


def _module_file(folder: Path) -> Path:
    return folder / (MODULE + importlib.machinery.EXTENSION_SUFFIXES[0])


def built() -> bool:
    """Whether the module for these sources is in the cache."""
    return _module_file(_folder()).is_file()


def failed() -> bool:
    """Whether building it for these sources failed here before (``build`` leaves a note)."""
    return _failure_note(_folder()).is_file()


def _failure_note(folder: Path) -> Path:
    return folder.parent / (folder.name + ".failed")


def load():
    """The compiled module from the cache, or None when it is not built (for these sources)."""
    path = _module_file(_folder())
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location(MODULE, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    missing = [n for n in SIGNATURES if not hasattr(module, n)]
    if missing:  # pragma: no cover - a module of other sources under this key
        raise ImportError(f"{path}: lacks {missing}")
    return module


def build() -> bool:
    """Build the module into the cache (a child process; one build at a time); True when it
    is there afterwards."""
    folder = _folder()
    if _module_file(folder).is_file():
        return True
    if _failure_note(folder).is_file():
        return False
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        log.warning("the kernels could not be compiled ahead of time: %s", e)
        return False
    lock = folder.parent / (folder.name + ".lock")
    with open(lock, "w") as fh:
        try:
            import fcntl
            fcntl.flock(fh, fcntl.LOCK_EX)  # (another process may be building it)
        except ImportError:  # pragma: no cover - not POSIX: no lock
            pass
        if _module_file(folder).is_file():
            return True
        tmp = Path(tempfile.mkdtemp(prefix=folder.name + ".", dir=folder.parent))
        t0 = time.perf_counter()
        log.info("compiling the solver's kernels once into %s (about half a minute)", folder)
        try:
            run = subprocess.run([sys.executable, "-m", "quadruped_gui.nlp.kernels_build", str(tmp)],
                                 capture_output=True, text=True, timeout=BUILD_TIMEOUT)
            if run.returncode != 0 or not _module_file(tmp).is_file():
                why = ((run.stderr or run.stdout).strip().splitlines() or [f"exit {run.returncode}"])[-1]
                log.warning("the kernels could not be compiled ahead of time (%s): they are compiled just "
                            "in time instead; delete %s to try again", why, _failure_note(folder))
                _failure_note(folder).write_text(why + "\n")
                return False
            os.replace(tmp, folder)
        except (OSError, subprocess.SubprocessError) as e:
            log.warning("the kernels could not be compiled ahead of time: %s", e)
            return False
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        log.info("kernels compiled in %.1f s", time.perf_counter() - t0)
        return True
