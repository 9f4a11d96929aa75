"""The application window: ``App`` and ``main`` (kept here for ``quadruped_gui.app.main``).

The window is built in ``quadruped_gui/gui/``: a display-free ``document`` and the
panels around it, wired by ``gui/shell.py``.
"""

from .gui.document import default_scenario  # noqa: F401
from .gui.shell import App, main, run  # noqa: F401

if __name__ == "__main__":
    import sys

    sys.exit(main())
