"""Frequency-response helpers shared by the tests: python-control's own evaluation (``sys(j w)``),
independent of dostudy's evaluator, so realizations are compared by something they do not use."""

import numpy as np
from numpy.testing import assert_allclose

#: the default grid [rad/s], wide enough for the HDD data (10 Hz .. 100 kHz) and the toy models
W = np.geomspace(1e-2, 1e7, 300)


def control_freqresp(sys, w=W) -> np.ndarray:
    """``sys(j w)`` by python-control, one row per frequency (MIMO flattened)."""
    return np.array([np.asarray(sys(1j * wk)).reshape(-1) for wk in w])


def assert_same_frf(a, b, w=W, rtol=1e-7):
    """``a`` and ``b`` have the same frequency response on ``w`` (``rtol``, small absolute floor)."""
    fa, fb = control_freqresp(a, w), control_freqresp(b, w)
    assert_allclose(fa, fb, rtol=rtol, atol=1e-12 * np.max(np.abs(fb)))
