"""Tests of dostudy.models.hdd: the HDD models of eqs. (24)-(26)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.models import ModelType, classify, hdd_models


def freqresp(sys, w):
    return np.array([complex(sys(1j * wi)) for wi in w])


def test_hdd_models_eqs_24_to_26():
    m = hdd_models()
    p = m.params
    assert p.resonance_frequency == pytest.approx(2 * math.pi * 5930.0)
    w = np.logspace(1, 6, 50)
    # P_id = P_n P_r (eq. 24)
    assert_allclose(freqresp(m.P_id, w), freqresp(m.P_n, w) * freqresp(m.P_r, w), rtol=1e-10, atol=0)
    # DC gain of P_n is K_t / K_s (eq. 25); P_r has unit DC gain (eq. 26)
    assert_allclose(abs(m.P_n(0)), p.torque_constant / p.spring_coefficient, rtol=1e-12, atol=0)
    assert_allclose(abs(m.P_r(0)), 1.0, rtol=1e-12, atol=0)
    # resonance peak of P_r is 1/(2 zeta sqrt(1 - zeta^2)) at wn sqrt(1 - 2 zeta^2)
    z, wn = p.damping_ratio, p.resonance_frequency
    assert_allclose(
        abs(m.P_r(1j * wn * math.sqrt(1 - 2 * z**2))), 1 / (2 * z * math.sqrt(1 - z**2)), rtol=1e-9, atol=0
    )
    c = classify(m.P_n)
    assert c.stable and c.minimum_phase and c.relative_degree == 2
    assert c.model_type is ModelType.MP_STRICTLY_PROPER  # Section 5.1: second row of Table 3
    assert classify(m.P_id).order == 4 and classify(m.P_r).order == 2
