"""Shared test configuration: the repository root on ``sys.path``, hypothesis profiles (derandomized in CI).

The test folders mirror the package (``tests/lti/`` for ``dostudy/lti/`` ...); ``tests/tools/``
tests the repository's ``tools/`` and imports it as the package ``tools`` (``from
tools.book_paths import ...``), which needs the repository root on ``sys.path`` also when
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

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=25,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.register_profile("dev", deadline=None, max_examples=25)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))


@pytest.fixture(scope="session")
def hdd_plant():
    """The HDD generalized plant of eq. (12): P = P_id P_n^-1 (= P_r) with Table 2 weights."""
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import fictitious_plant, generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    return generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2)
