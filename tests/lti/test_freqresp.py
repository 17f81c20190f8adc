"""Tests of dostudy.lti.freqresp: the one frequency-response evaluator and the continuous phase."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.lti.freqresp import FrequencyEvaluator, freqresp, phase_deg

W = np.logspace(-2, 4, 200)


def test_freqresp_matches_python_control_for_tf_and_ss():
    P = control.tf([2.0, 1.0], [1.0, 0.3, 100.0]) * control.tf([1.0], [1.0, 5.0])
    ref = np.array([complex(P(1j * w)) for w in W])
    assert_allclose(freqresp(P, W), ref, rtol=1e-10, atol=0)
    assert_allclose(freqresp(control.ss(P), W), ref, rtol=1e-9, atol=0)
    # the shape of w is kept
    assert freqresp(P, W.reshape(20, 10)).shape == (20, 10)
    ev = FrequencyEvaluator(control.ss(P))
    assert_allclose(ev.dc_gain(), complex(P(0)), rtol=1e-12, atol=0)
    assert ev.evals == 0 and ev(W).size == W.size and ev.evals == W.size


def test_phase_is_continuous_through_minus_180():
    # three poles at -1: phase -3 atan(w), no wrap at -180 deg; an RHP zero adds -atan(w/2)
    P = control.tf([-1.0, 2.0], [1.0, 3.0, 3.0, 1.0])
    expected = -3 * np.degrees(np.arctan(W)) - np.degrees(np.arctan(W / 2.0))
    assert_allclose(phase_deg(P, W), expected, rtol=1e-12, atol=1e-10)
    assert_allclose(phase_deg(P, [0.0]), [0.0], rtol=0, atol=1e-12)
    # a negative gain adds -180 deg
    assert_allclose(phase_deg(-control.tf([1.0], [1.0, 1.0]), [0.0]), [-180.0], rtol=0, atol=1e-12)
    with pytest.raises(InvalidParameterError):
        phase_deg(P, [-1.0])
    with pytest.raises(InvalidParameterError):
        phase_deg(P, [math.nan])
