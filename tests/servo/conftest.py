"""Fixtures of the servo tests: the HDD models and the study's outer loop."""

import pytest

from dostudy.models import hdd_models
from dostudy.servo import outer_loop
from tests.scopes import MODULE


@pytest.fixture(scope=MODULE)
def hdd():
    return hdd_models()


@pytest.fixture(scope=MODULE)
def outer(hdd):
    return outer_loop(hdd.P_n, hdd.P_id)
