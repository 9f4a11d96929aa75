"""quadruped-gui: design, optimise and replay motions of a quadruped robot (SRBD)."""

__version__ = "0.1.0"
