"""Tests of dostudy.do.conventional: the low-pass Q filter and the conventional DO of Section 2.1."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.do import DisturbanceObserver, allpass_inverse, conventional_do, lowpass_q
from dostudy.errors import ImaginaryAxisError, InvalidParameterError, ModelError
from dostudy.lti import freqresp
from dostudy.models import ModelType, hdd_models
from tests.scopes import MODULE


def fhz(sys, f_hz):
    """Frequency response at f [Hz]."""
    return freqresp(sys, 2 * math.pi * np.asarray(f_hz, dtype=float))


def column(sys: control.StateSpace, j: int) -> control.StateSpace:
    return control.ss(sys.A, sys.B[:, j : j + 1], sys.C, sys.D[:, j : j + 1])


@pytest.fixture(scope=MODULE)
def hdd():
    return hdd_models()


@pytest.mark.parametrize("family", ["butterworth", "binomial"])
def test_lowpass_q_unit_dc_and_bandwidth(family):
    Q = lowpass_q(1000.0, 3, family=family)
    assert_allclose(fhz(Q, np.array([0.0])), [1.0], rtol=1e-12, atol=1e-12)
    mag = abs(fhz(Q, np.array([1000.0]))[0])
    expected = 1 / math.sqrt(2) if family == "butterworth" else 2 ** (-1.5)
    assert_allclose(mag, expected, rtol=1e-9, atol=0)


def test_lowpass_q_damping_override():
    wq = 2 * math.pi * 100.0
    Q = lowpass_q(100.0, 2, damping=0.3)
    f = np.logspace(0, 4, 50)
    s = 2j * math.pi * f
    assert_allclose(fhz(Q, f), wq**2 / (s**2 + 0.6 * wq * s + wq**2), rtol=1e-12, atol=0)


def test_conventional_do_equals_formula(hdd):
    do = conventional_do(hdd.P_n, bandwidth_hz=800.0)
    assert isinstance(do, DisturbanceObserver) and do.name == "conventional"
    assert do.model_type is ModelType.MP_STRICTLY_PROPER
    assert do.design_value("bandwidth_hz") == 800.0
    Q = do.Q
    f = np.logspace(0, 5, 60)
    q = fhz(Q, f)
    pn = fhz(hdd.P_n, f)
    expected = q / (1 - q) / pn  # eq. (14)
    assert_allclose(fhz(do.C_DO, f), expected, rtol=1e-8, atol=0)
    assert_allclose(fhz(column(do.block, 0), f), expected, rtol=1e-8, atol=0)
    assert_allclose(fhz(column(do.block, 1), f), -q / (1 - q), rtol=1e-8, atol=0)
    assert_allclose(fhz(do.C_U, f), q / (1 - q), rtol=1e-8, atol=0)
    assert do.q_order == 2 and do.order == 2  # Q of the relative degree of P_n


def test_conventional_do_of_a_non_minimum_phase_model():
    # a non-minimum-phase P_n is inverted by the all-pass based inverse (eq. 16), as the
    # proposed DO is: C_DO = Q/(1-Q) A/(gain B_s B_bar), C_U = Q/(1-Q) B_us/B_bar
    P_n = control.tf([-1.0, 1.0], [1.0, 2.0, 1.0])  # zero at s = +1, relative degree 1
    do = conventional_do(P_n, bandwidth_hz=10.0)
    assert do.model_type is ModelType.NMP_STRICTLY_PROPER and do.q_order == 1
    inv = allpass_inverse(P_n)
    f = np.logspace(-2, 3, 80)
    q = fhz(do.Q, f)
    assert_allclose(fhz(do.C_DO, f), q / (1 - q) * fhz(inv.inverse, f), rtol=1e-8, atol=0)
    assert_allclose(fhz(do.C_U, f), q / (1 - q) * fhz(inv.allpass, f), rtol=1e-8, atol=0)
    # the all-pass: (s - 1)/(-(s + 1)), unit gain, +1 at DC
    s = 2j * math.pi * f
    assert_allclose(fhz(inv.allpass, f), (s - 1) / (-(s + 1)), rtol=1e-12, atol=0)
    assert do.inverse.n_unstable_zeros == 1


def test_conventional_do_bad_input(hdd):
    with pytest.raises(ModelError, match="improper"):
        conventional_do(hdd.P_n, bandwidth_hz=100.0, order=1)
    with pytest.raises(InvalidParameterError, match="bandwidth_hz"):
        conventional_do(hdd.P_n, bandwidth_hz=-1.0)
    with pytest.raises(ImaginaryAxisError):
        conventional_do(control.tf([1.0, 0.0, 1.0], [1.0, 2.0, 1.0, 1.0]), bandwidth_hz=10.0)
    with pytest.raises(InvalidParameterError, match="family"):
        lowpass_q(10.0, 2, family="chebyshev")
    with pytest.raises(InvalidParameterError, match="damping"):
        lowpass_q(10.0, 3, damping=0.5)


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_conventional_do_with_a_damping_and_its_parts(hdd):
    # the damping reaches Q: Q = wq^2 / (s^2 + 2 zeta wq s + wq^2) with zeta = 0.3
    do = conventional_do(hdd.P_n, bandwidth_hz=800.0, damping=0.3)
    wq = 2 * math.pi * 800.0
    f = np.logspace(1, 5, 40)
    s = 2j * math.pi * f
    q = wq**2 / (s**2 + 0.6 * wq * s + wq**2)
    assert_allclose(fhz(do.Q, f), q, rtol=1e-10, atol=0)
    assert_allclose(fhz(do.C_DO, f), q / (1 - q) / fhz(hdd.P_n, f), rtol=1e-8, atol=0)
    assert do.design_value("damping") == 0.3
    # the parts: Q/(1-Q) and the inverse P_n^-1 (all-pass part 1 for a minimum-phase P_n)
    assert_allclose(fhz(do.parts.Q_shifted, f), q / (1 - q), rtol=1e-8, atol=0)
    assert_allclose(fhz(do.parts.inverse, f), 1 / fhz(hdd.P_n, f), rtol=1e-8, atol=0)
    assert do.parts.compensator is None and do.parts.optional_filter is None
    with pytest.raises(ModelError, match="relative degree 2: Q P_n\\^-1 is improper; use order >= 2"):
        conventional_do(hdd.P_n, bandwidth_hz=800.0, order=1)
