import pytest

from builders import make_scenario


@pytest.fixture
def small_scenario():
    return make_scenario()


@pytest.fixture(autouse=True)
def config_dir(tmp_path_factory, monkeypatch):
    """The window's settings (recent files) go to a temporary folder, never the user's."""
    path = tmp_path_factory.mktemp("config")
    monkeypatch.setenv("QUADRUPED_GUI_CONFIG_DIR", str(path))
    return path
