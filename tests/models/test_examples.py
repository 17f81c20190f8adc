"""Tests of dostudy.models.examples: random nominal models of every Table 3 type."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dostudy.errors import InvalidParameterError
from dostudy.models import ModelType, classify, random_plant


@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(list(ModelType)), stable=st.booleans())
def test_random_plant_has_the_requested_type(seed, kind, stable):
    P = random_plant(np.random.default_rng(seed), kind, stable=stable)
    c = classify(P)
    assert c.model_type is kind
    assert c.stable is stable
    assert not c.marginal_poles and not c.marginal_zeros


def test_random_plant_bad_input():
    rng = np.random.default_rng(0)
    with pytest.raises(InvalidParameterError, match="freq_range"):
        random_plant(rng, ModelType.MP_BIPROPER, freq_range=(10.0, 1.0))
    with pytest.raises(InvalidParameterError, match="too small"):
        random_plant(rng, ModelType.NMP_STRICTLY_PROPER, order=1)
