"""Tests of dostudy.validation: the argument checks shared by every layer."""

import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from dostudy.errors import InvalidParameterError
from dostudy.validation import as_1d_finite, check_finite, check_int, check_positive, frequency_grid


def test_scalar_checks():
    assert check_finite("x", 2) == 2.0 and isinstance(check_finite("x", 2), float)
    assert check_positive("x", 1e-300) == 1e-300
    assert check_int("n", np.int64(3)) == 3
    for bad in (math.nan, math.inf, "a", None):
        with pytest.raises(InvalidParameterError, match="x"):
            check_finite("x", bad)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(InvalidParameterError, match="x"):
            check_positive("x", bad)
    for bad in (True, 2.0, "3"):
        with pytest.raises(InvalidParameterError, match="n"):
            check_int("n", bad)


def test_array_checks():
    assert_array_equal(as_1d_finite("v", [1, 2]), [1.0, 2.0])
    assert_array_equal(frequency_grid([1.0, 10.0, 100.0]), [1.0, 10.0, 100.0])
    with pytest.raises(InvalidParameterError, match="NaN/inf"):
        as_1d_finite("v", [1.0, math.nan])
    with pytest.raises(InvalidParameterError, match="1-D"):
        as_1d_finite("v", [[1.0, 2.0]])
    with pytest.raises(InvalidParameterError, match="non-empty"):
        as_1d_finite("v", [])
    with pytest.raises(InvalidParameterError, match="> 0"):
        frequency_grid([0.0, 1.0])
    with pytest.raises(InvalidParameterError, match="increasing"):
        frequency_grid([2.0, 1.0])
