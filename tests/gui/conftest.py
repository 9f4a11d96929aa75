"""GUI tests run on a real X display: the one in DISPLAY when it works, else a virtual
one (Xvfb) started here for the session. Skipped, saying why, only when neither can
be had."""

from __future__ import annotations

import os

import pytest

from xdisplay import VirtualDisplay, display_usable

_state: dict = {}


def _display_reason() -> str | None:
    """None when a display is ready (starting Xvfb if needed), else why not."""
    if "reason" in _state:
        return _state["reason"]
    ok, why = display_usable()
    reason = None
    if not ok:
        vd = VirtualDisplay(1600, 1000, 24)
        try:
            vd.start()
            ok, why2 = display_usable()
            if ok:
                _state["xvfb"] = vd
            else:
                vd.stop()
                reason = f"no usable X display ({why}); Xvfb started but Tk cannot use it ({why2})"
        except RuntimeError as e:
            reason = f"no usable X display ({why}) and a virtual one could not be started: {e}"
    _state["reason"] = reason
    return reason


@pytest.fixture(scope="session", autouse=True)
def x_display():
    reason = _display_reason()
    if reason:
        pytest.skip(reason)
    yield os.environ.get("DISPLAY")
    vd = _state.pop("xvfb", None)
    if vd is not None:
        vd.stop()


def pytest_collection_modifyitems(items):
    here = os.path.dirname(__file__)
    for item in items:
        if str(item.fspath).startswith(here):
            item.add_marker(pytest.mark.gui)
