import pytest

from builders import make_scenario
from quadruped_gui.nlp import kernels


@pytest.fixture(autouse=True, scope="session")
def compiled_kernels():
    """Solves in the test process use the compiled kernels, as the window's solver
    process and study workers do (they load them at start), whichever tests run; the
    numpy blocks are tested on their own and against the kernels."""
    kernels.warm_up()


@pytest.fixture
def small_scenario():
    return make_scenario()


@pytest.fixture(autouse=True)
def config_dir(tmp_path_factory, monkeypatch):
    """The window's settings (recent files) go to a temporary folder, never the user's."""
    path = tmp_path_factory.mktemp("config")
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(path))
    return path


@pytest.fixture(autouse=True)
def state_dir(tmp_path_factory, monkeypatch):
    """The window's recovery files and log go to a temporary folder, never the user's."""
    path = tmp_path_factory.mktemp("state")
    monkeypatch.setenv("QUADRUPED_GUI_STATE_DIR", str(path))
    return path
