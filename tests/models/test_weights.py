"""Tests of eq. (2) and Table 2 (dostudy.models.weights)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.models import classify, sp_weight, table2_weights


def mag_db(sys, f_hz):
    return 20 * np.log10(np.abs(sys(2j * np.pi * np.atleast_1d(f_hz))))


@given(
    M_db=st.floats(-60, 60),
    A_db=st.floats(-60, 60),
    wb_hz=st.floats(1.0, 1e5),
    n=st.integers(1, 4),
)
def test_limits_of_eq2(M_db, A_db, wb_hz, n):
    if abs(M_db - A_db) < 1e-3:
        return
    W = sp_weight(M_db, A_db, wb_hz, n)
    # |W(0)| = 1/A and |W(j inf)| = 1/M: the inverse weight runs from A to M
    assert_allclose(-mag_db(W, 0.0), A_db, rtol=0, atol=1e-9)
    num, den = W.num[0][0], W.den[0][0]
    assert_allclose(-20 * math.log10(abs(num[0] / den[0])), M_db, rtol=0, atol=1e-9)
    c = classify(W)
    assert c.stable and c.minimum_phase and c.order == n and c.relative_degree == 0


def test_table2_claims_of_the_text():
    W1, W2 = table2_weights()
    # "|W1^-1| is -40 dB at 10 Hz" (Section 4): within 0.1 dB
    assert_allclose(-mag_db(W1, 10.0), -40.0, rtol=0, atol=0.1)
    # "|W2^-1| is -40 dB at 100 kHz": the high-frequency level is reached there within 0.1 dB
    assert_allclose(-mag_db(W2, 1e5), -40.0, rtol=0, atol=0.1)
    # |W2^-1| has dropped 3 dB from its 0 dB low-frequency level near 500 Hz ("approximately 500 Hz")
    f = np.logspace(1, 5, 4001)
    inv2 = -mag_db(W2, f)
    f3 = f[np.argmax(inv2 < -3.0)]
    assert 300.0 < f3 < 800.0
    assert W1.ninputs == W1.noutputs == 1 and classify(W1).order == 2


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.0, 0.0, 1000.0, 2), "M != A"),
        ((0.0, -40.0, 0.0, 2), "wb_hz"),
        ((0.0, -40.0, -5.0, 2), "wb_hz"),
        ((0.0, -40.0, 1000.0, 0), "order n"),
        ((0.0, -40.0, 1000.0, 1.5), "order n"),
        ((float("nan"), -40.0, 1000.0, 2), "finite"),
        ((0.0, float("inf"), 1000.0, 2), "finite"),
    ],
)
def test_bad_weight_parameters(args, match):
    with pytest.raises(InvalidParameterError, match=match):
        sp_weight(*args)


def test_sensor_noise_weight_shape_and_errors():
    import math

    import pytest

    from dostudy.errors import InvalidParameterError
    from dostudy.models.weights import sensor_noise_weight

    Wn = sensor_noise_weight(1e-3, 2.0e4, 100.0)
    mag = lambda f: abs(complex(Wn(2j * math.pi * f)))  # noqa: E731
    assert math.isclose(mag(1.0), 1e-3, rel_tol=1e-6)
    assert math.isclose(mag(1e12), 0.1, rel_tol=1e-6)
    assert math.isclose(mag(2.0e4), 1e-3 * math.sqrt(2), rel_tol=1e-2)  # the corner: +3 dB
    assert sensor_noise_weight(1e-3, 2.0e4, 1.0).poles().size == 0
    for bad in ((0.0, 2e4, 10.0), (1e-3, -1.0, 10.0), (1e-3, 2e4, 0.5), (float("nan"), 2e4, 10.0)):
        with pytest.raises(InvalidParameterError):
            sensor_noise_weight(*bad)
