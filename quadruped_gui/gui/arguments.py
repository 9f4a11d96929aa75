"""The window's command-line arguments, display-free so that the command line can offer them
without loading the window (``quadruped-gui [gui] [SCENARIO] [--worker …]``)."""

from __future__ import annotations

import argparse


def gui_arguments(g: argparse.ArgumentParser) -> None:
    """The window's arguments (``quadruped-gui [gui] [SCENARIO] [--worker …]``)."""
    g.add_argument("scenario", nargs="?", help="a scenario file to open")
    g.add_argument("--worker", choices=("process", "thread"), default="process",
                   help="run the solver in a child process (default) or a thread")
    g.add_argument("--scaling", type=float, metavar="FACTOR",
                   help="draw the window FACTOR times larger than the display's Tk scaling "
                        "(1.5: as on a 150%% desktop)")
