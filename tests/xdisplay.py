"""A virtual X server (Xvfb) for the GUI tests, screenshots and benchmarks.

``VirtualDisplay().start()`` runs ``Xvfb -displayfd … -screen 0 WxHx24`` (Xvfb picks
a free display number and writes it back, so parallel runs do not collide) and sets
``DISPLAY``; ``stop()`` ends it and restores the previous ``DISPLAY``.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import time


class VirtualDisplay:
    def __init__(self, width: int = 1600, height: int = 1000, depth: int = 24):
        self.size = (width, height, depth)
        self.proc: subprocess.Popen | None = None
        self.display: str | None = None
        self._previous = None

    def start(self, timeout: float = 10.0) -> str:
        """Start Xvfb and set DISPLAY; returns the display (":N"). Raises RuntimeError."""
        exe = shutil.which("Xvfb")
        if exe is None:
            raise RuntimeError("Xvfb is not installed (Debian package xvfb)")
        r, w = os.pipe()
        w_, h_, d_ = self.size
        try:
            self.proc = subprocess.Popen(
                [exe, "-displayfd", str(w), "-screen", "0", f"{w_}x{h_}x{d_}", "-nolisten", "tcp",
                 "-noreset"], pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        finally:
            os.close(w)
        buf = b""
        deadline = time.monotonic() + timeout
        try:
            while not buf.endswith(b"\n"):
                left = deadline - time.monotonic()
                if left <= 0 or self.proc.poll() is not None:
                    break
                ready, _, _ = select.select([r], [], [], left)
                if not ready:
                    break
                chunk = os.read(r, 64)
                if not chunk:
                    break
                buf += chunk
        finally:
            os.close(r)
        if not buf.strip().isdigit():
            err = b""
            if self.proc.poll() is not None and self.proc.stderr is not None:
                err = self.proc.stderr.read()[-400:]
            self.stop()
            raise RuntimeError(f"Xvfb did not start: {err.decode(errors='replace').strip() or 'no display number'}")
        self.display = ":" + buf.strip().decode()
        self._previous = os.environ.get("DISPLAY")
        os.environ["DISPLAY"] = self.display
        return self.display

    def stop(self) -> None:
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.terminate()
                try:
                    self.proc.wait(5)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(5)
            if self.proc.stderr is not None:
                self.proc.stderr.close()
            self.proc = None
        if self.display is not None:
            if self._previous is None:
                os.environ.pop("DISPLAY", None)
            else:
                os.environ["DISPLAY"] = self._previous
            self.display = None


def display_usable() -> tuple[bool, str]:
    """Whether a Tk window can be opened on the current DISPLAY (and why not)."""
    if not os.environ.get("DISPLAY"):
        return False, "DISPLAY is not set"
    try:
        import tkinter

        root = tkinter.Tk()
        root.destroy()
        return True, ""
    except Exception as e:  # TclError, or tkinter missing
        return False, f"{type(e).__name__}: {e}"


def screenshot(path: str, window: str = "root") -> None:
    """Save the screen (ImageMagick ``import -window root``) as a PNG."""
    subprocess.run(["import", "-window", window, str(path)], check=True, timeout=30)
