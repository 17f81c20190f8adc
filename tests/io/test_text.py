"""Tests of dostudy.io.text: the dash for values that do not apply, the bound for rounding noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dostudy.errors import InvalidParameterError
from dostudy.io.text import DASH, dash_or, rounding_bound


@pytest.mark.parametrize("x", [None, math.nan, math.inf, -math.inf, np.float64("nan")])
def test_what_does_not_apply_is_a_dash(x):
    assert dash_or(x, ".3f") == DASH


@pytest.mark.parametrize(("x", "spec", "text"), [
    (0.58449, ".3f", "0.584"), (np.float64(-7.61), "+.1f", "-7.6"), (3, ".2f", "3.00"),
    (np.int64(26), "d", "26")])
def test_a_number_is_formatted(x, spec, text):
    assert dash_or(x, spec) == text


@pytest.mark.parametrize(("x", "text"), [(3.7e-7, "< 1e-6"), (6.2e-7, "< 1e-6"), (1.1e-6, "< 1e-5"),
                                         (0.5, "< 1e0"), (0.0, "0")])
def test_the_bound_is_the_next_power_of_ten(x, text):
    assert rounding_bound(x) == text
    if x > 0:
        assert x < float(text[2:])


@pytest.mark.parametrize("bad", [-1e-9, math.nan, math.inf])
def test_a_bound_of_no_magnitude_is_refused(bad):
    with pytest.raises(InvalidParameterError, match="finite value >= 0"):
        rounding_bound(bad)
