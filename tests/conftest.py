import pytest

from builders import make_scenario


@pytest.fixture
def small_scenario():
    return make_scenario()
