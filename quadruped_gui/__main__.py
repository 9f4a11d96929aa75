"""``python -m quadruped_gui``: the command line (no arguments: the window)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
