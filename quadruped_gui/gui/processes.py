"""What the window's child processes share (the solver's and the plan checker's)."""

from __future__ import annotations

import multiprocessing as mp
import os
import threading


def exit_with_parent() -> None:
    """In a child process: end at once when the window's process is gone (killed, crashed).
    A pool's worker holds both ends of its job pipe, so without this it would wait for
    jobs forever."""
    parent = mp.parent_process()
    if parent is None:
        return

    def watch():
        parent.join()
        os._exit(0)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
