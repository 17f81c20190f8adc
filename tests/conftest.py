"""Shared test configuration: the repository root on ``sys.path``, hypothesis profiles (derandomized in CI).

The test folders mirror the package (``tests/lti/`` for ``dostudy/lti/`` ...); ``tests/tools/``
tests the repository's ``tools/`` and imports it as the package ``tools`` (``from
tools.viewer import ...``), which needs the repository root on ``sys.path`` also when
pytest is started as ``.venv/bin/pytest`` rather than ``python -m pytest``.
"""

import os
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tests.scopes import SESSION  # noqa: E402 (needs the repository root on sys.path)

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=25,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.register_profile("dev", deadline=None, max_examples=25)
# mutmut's stats pass (``make mutate``) gives the shared fixtures function scope (tests/scopes.py)
settings.register_profile(
    "mutmut-stats",
    parent=settings.get_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                           HealthCheck.differing_executors],
)
# mutmut runs pytest several times in one process (stats pass, clean run): a test method of a class
# then meets a second instance of its class, which hypothesis refuses (differing_executors)
settings.register_profile(
    "mutmut",
    parent=settings.get_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.differing_executors],
)
settings.load_profile(
    "mutmut-stats"
    if os.environ.get("MUTANT_UNDER_TEST") == "stats"
    else "mutmut"
    if "MUTANT_UNDER_TEST" in os.environ
    else os.environ.get("HYPOTHESIS_PROFILE", "dev")
)


@pytest.fixture(scope=SESSION)
def hdd_plant():
    """The HDD generalized plant of eq. (12): P = P_id P_n^-1 (= P_r) with Table 2 weights."""
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import fictitious_plant, generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    return generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2)


def pytest_collection_modifyitems(config, items):
    """Under ``mutmut run`` only (``make mutate``): fastest tests first, from mutmut's own timings.

    mutmut runs each mutant with ``pytest -x`` on the tests that cover the mutated function,
    in no particular order; running the cheap ones first lets a killed mutant stop after
    seconds instead of after the 20 s property tests. mutmut runs pytest inside ``mutants/``,
    where ``mutmut-stats.json`` holds the duration of every test (new tests, not yet timed,
    run first). Outside mutmut the order is untouched.
    """
    if "MUTANT_UNDER_TEST" not in os.environ:
        return
    stats = Path("mutmut-stats.json")
    if not stats.exists():
        return
    import json

    duration = json.loads(stats.read_text()).get("duration_by_test", {})
    items.sort(key=lambda item: duration.get(item.nodeid, 0.0))
