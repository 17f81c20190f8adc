"""Tests of dostudy.do.compensator: eqs. (19)-(20) and the phase loss behind Propositions 1-2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.do import (
    CompensatorSpec,
    compensator_structure,
    equal_bandwidth_complex_tau,
    equal_bandwidth_real_tau,
    lowpass_compensator,
    phase_loss,
)
from dostudy.errors import InvalidParameterError
from dostudy.lti.convert import relative_degree
from dostudy.lti.freqresp import phase_deg


def fr(sys, w):
    """Frequency response of a SISO system at w [rad/s]."""
    return np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel()


W = np.logspace(-2, 3, 301)


def test_compensator_eq20_unit_dc_and_poles():
    C = lowpass_compensator(real_poles=(50.0,), complex_poles=((200.0, 0.3),))
    assert relative_degree(C) == 3
    assert_allclose(fr(C, [0.0]), [1.0], rtol=1e-12, atol=1e-12)
    expected = np.sort_complex(
        np.array([-50.0, -60 + 200j * math.sqrt(1 - 0.09), -60 - 200j * math.sqrt(0.91)])
    )
    assert_allclose(np.sort_complex(C.poles()), expected, rtol=1e-10, atol=1e-10)
    spec = CompensatorSpec(real_poles=(50.0,), complex_poles=((200.0, 0.3),))
    assert spec.structure == (1, 1) and spec.relative_degree == 3
    assert_allclose(spec.frequency_response(W), fr(C, W), rtol=1e-10, atol=1e-14)
    assert_allclose(fr(spec.state_space(), W), fr(C, W), rtol=1e-9, atol=1e-14)


def test_compensator_spec_validation():
    for bad in (
        dict(real_poles=(0.0,)),
        dict(real_poles=(-1.0,)),
        dict(real_poles=(math.nan,)),
        dict(complex_poles=((10.0, 0.0),)),
        dict(complex_poles=((10.0, -0.2),)),
        dict(complex_poles=((math.inf, 0.5),)),
        dict(complex_poles=((10.0,),)),
    ):
        with pytest.raises(InvalidParameterError):
            CompensatorSpec(**bad)
    with pytest.raises(InvalidParameterError):
        CompensatorSpec.from_parameters((1, 0), taus=(1.0, 2.0), zetas=(0.5,))


def test_compensator_structure():
    assert compensator_structure(2) == (1, 0)
    assert compensator_structure(3) == (1, 1)
    assert compensator_structure(4, prefer_complex=False) == (0, 4)
    assert compensator_structure(0) == (0, 0)
    with pytest.raises(InvalidParameterError):
        compensator_structure(-1)
    with pytest.raises(InvalidParameterError):
        compensator_structure(1.5)


def test_phase_loss_analytic():
    # one real pole: 45 deg at w = tau; complex pair: 90 deg at w = tau, any zeta
    assert_allclose(phase_loss(CompensatorSpec(real_poles=(10.0,)), 10.0), 45.0, rtol=1e-12, atol=1e-12)
    for z in (0.05, 0.5, 0.9):
        assert_allclose(
            phase_loss(CompensatorSpec(complex_poles=((10.0, z),)), 10.0), 90.0, rtol=1e-12, atol=1e-9
        )
    # closed form vs. zero/pole-factor sum of the transfer function, across 180 deg
    spec = CompensatorSpec(real_poles=(3.0, 30.0), complex_poles=((100.0, 0.1),))
    w = np.logspace(-1, 4, 200)
    assert_allclose(phase_loss(spec, w), phase_loss(spec.transfer_function(), w), rtol=1e-10, atol=1e-8)
    assert np.all(np.diff(phase_loss(spec, w)) > 0)
    # Proposition 2 at the same tau: a complex pair loses less phase below tau than two real poles
    wl = np.logspace(-2, -0.05, 20) * 100.0
    assert np.all(
        phase_loss(CompensatorSpec(complex_poles=((100.0, 0.5),)), wl)
        < phase_loss(CompensatorSpec(real_poles=(100.0, 100.0)), wl)
    )
    with pytest.raises(InvalidParameterError):
        phase_deg(spec, [-1.0])


def test_bandwidth_closed_forms():
    for z in (0.2, 0.5, 1 / math.sqrt(2), 1.3):
        tau = equal_bandwidth_complex_tau(100.0, z)
        assert_allclose(CompensatorSpec(complex_poles=((tau, z),)).bandwidth(), 100.0, rtol=1e-9, atol=0)
    assert_allclose(equal_bandwidth_complex_tau(100.0, 1 / math.sqrt(2)), 100.0, rtol=1e-12, atol=0)
    tr = equal_bandwidth_real_tau(100.0, 2)
    assert_allclose(CompensatorSpec(real_poles=(tr, tr)).bandwidth(), 100.0, rtol=1e-9, atol=0)
    assert_allclose(tr / 100.0, 1.0 / math.sqrt(math.sqrt(2) - 1), rtol=1e-12, atol=0)


def test_compensator_spec_bandwidth_identity_error():
    with pytest.raises(InvalidParameterError):
        CompensatorSpec().bandwidth()


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_poles_and_state_space_of_each_spec():
    import control

    spec = CompensatorSpec(real_poles=(2.0, 50.0), complex_poles=((10.0, 0.6),))
    # poles: -tau for each real pole, tau (-zeta +- j sqrt(1 - zeta^2)) for a pair
    expected = [-2.0, -50.0, 10.0 * complex(-0.6, 0.8), 10.0 * complex(-0.6, -0.8)]
    assert spec.poles().dtype == complex
    assert_allclose(np.sort_complex(spec.poles()), np.sort_complex(expected), rtol=1e-12)
    ss = spec.state_space()
    assert ss.nstates == 4
    assert_allclose(np.sort_complex(np.linalg.eigvals(ss.A)), np.sort_complex(expected), rtol=1e-12)
    assert_allclose(fr(ss, W), spec.frequency_response(W), rtol=1e-10, atol=1e-14)
    assert_allclose(fr(spec.transfer_function(), W), spec.frequency_response(W), rtol=1e-10, atol=1e-14)
    # the identity spec (relative degree 0): a static unit gain, no pole
    ident = CompensatorSpec()
    assert ident.poles().size == 0 and ident.poles().dtype == complex
    s0 = ident.state_space()
    assert isinstance(s0, control.StateSpace) and s0.nstates == 0
    assert_allclose(np.asarray(s0.D), [[1.0]], atol=0)
    assert_allclose(ident.frequency_response(np.array([0, 1, 10])), [1.0, 1.0, 1.0], atol=0)


def test_compensator_checks_name_their_argument():
    with pytest.raises(InvalidParameterError, match="identity compensator \\(no pole\\) has no -3 dB"):
        CompensatorSpec().bandwidth()
    with pytest.raises(InvalidParameterError, match="relative_degree"):
        compensator_structure(1.5)
    with pytest.raises(InvalidParameterError, match="n must be an integer >= 1"):
        equal_bandwidth_real_tau(100.0, 0)
    with pytest.raises(InvalidParameterError, match="w_b"):
        equal_bandwidth_complex_tau(-1.0, 0.5)
    with pytest.raises(InvalidParameterError, match="zeta"):
        equal_bandwidth_complex_tau(100.0, 0.0)


def test_spec_normalizes_its_poles_and_counts_its_parameters():
    spec = CompensatorSpec(real_poles=[2, 3.5], complex_poles=[(10, 0.5)])
    assert spec.real_poles == (2.0, 3.5) and isinstance(spec.real_poles, tuple)
    assert spec.complex_poles == ((10.0, 0.5),)
    with pytest.raises(InvalidParameterError, match=r"real_poles\[1\] \(tau, rad/s\)"):
        CompensatorSpec(real_poles=(2.0, -1.0))
    counts = r"structure \(p=1, q=1\) needs 2 taus and 1 zetas, got 1 and 1"
    with pytest.raises(InvalidParameterError, match=counts):
        CompensatorSpec.from_parameters((1, 1), [10.0], [0.5])
