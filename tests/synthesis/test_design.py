"""Tests of dostudy.synthesis.design: the Q filter of eq. (13) and Theorem 1."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import (
    ImproperModelError,
    InvalidParameterError,
    NotSISOError,
    NotStabilizableError,
)
from dostudy.lti.hinfnorm import hinf_norm
from dostudy.models import hdd_models, table2_weights
from dostudy.synthesis.design import closed_loop_maps, design_q, theorem1_check
from tests.scopes import MODULE

W = np.geomspace(1e1, 1e6, 60)

#: two hinf_norm values of the same system (different realizations) agree to 2 x 2 rtol (rtol = 1e-6)
HINF_RTOL = 5e-6


@pytest.fixture(scope=MODULE)
def hdd_design():
    m = hdd_models()
    W1, W2 = table2_weights()
    return design_q(m.P_id, m.P_n, W1, W2)


def _frf(sys, w):
    return np.array([complex(sys(1j * wk)) for wk in w])


def test_hdd_q_order_and_certificate(hdd_design):
    d = hdd_design
    assert d.Q.nstates == 6  # Section 5.2: O(Q) = O(W1) + O(W2) + O(P_r) = 2 + 2 + 2
    assert d.fictitious_plant.nstates == 2
    assert d.theorem1.stable and d.theorem1.spectral_abscissa < 0
    assert d.theorem1.poles.size == 8  # states of P_r and Q
    # gamma is the verified norm of the weighted loop, eq. (12) closed with Q
    assert_allclose(hinf_norm(d.plant.sys.lft(d.Q, 1, 1)), d.gamma, rtol=HINF_RTOL, atol=0.0)
    assert d.gamma == d.synthesis.gamma


def test_q_shifted_is_q_over_one_minus_q(hdd_design):
    q = _frf(hdd_design.Q, W)
    assert_allclose(_frf(hdd_design.Q_shifted, W), q / (1 - q), rtol=1e-7, atol=1e-9)


def test_closed_loop_maps_match_formulas_and_lft(hdd_design):
    d = hdd_design
    E, U = closed_loop_maps(d.fictitious_plant, d.Q)
    q, p = _frf(d.Q, W), _frf(d.fictitious_plant, W)
    assert_allclose(_frf(E, W), (1 - q) / (1 - q + q * p), rtol=1e-7, atol=1e-10)
    assert_allclose(_frf(U, W), q * p / (1 - q + q * p), rtol=1e-7, atol=1e-10)
    # and the weighted maps of eq. (12) are W1 E and -W2 U
    W1, W2 = table2_weights()
    cl = d.plant.lft(d.Q)
    z1 = np.array([cl(1j * wk)[0, 0] for wk in W])
    z2 = np.array([cl(1j * wk)[1, 0] for wk in W])
    assert_allclose(z1, _frf(W1, W) * _frf(E, W), rtol=1e-6, atol=1e-9)
    assert_allclose(z2, -_frf(W2, W) * _frf(U, W), rtol=1e-6, atol=1e-9)


def test_theorem1_detects_instability():
    P = control.tf([1.0], [1.0, 1.0])
    # Q = 2 (static): 1 - Q + Q P = (s - 1 + 2)/(s + 1) - ... characteristic s + 1 - 2(s+1) + 2 = -s + 1
    th = theorem1_check(P, control.ss([], [], [], [[2.0]]))
    assert not th.stable
    assert_allclose(th.spectral_abscissa, 1.0, rtol=1e-12, atol=1e-12)


# the Theorem 1 property test over random plants of every Table 3 type is in test_certificates.py,
# checked by code independent of the library


def test_bad_input():
    m = hdd_models()
    W1, W2 = table2_weights()
    with pytest.raises(NotSISOError):
        design_q(control.rss(2, 2, 1), m.P_n, W1, W2)
    with pytest.raises(ImproperModelError):
        design_q(m.P_n, m.P_id, W1, W2)  # P = P_n / P_id has relative degree -2
    with pytest.raises(InvalidParameterError):
        design_q(control.tf([np.nan], [1.0, 1.0]), m.P_n, W1, W2)
    with pytest.raises(ImproperModelError):
        design_q(m.P_id, m.P_n, control.tf([1.0, 0.0], [1.0]), W2)
    # an unstable weight is invisible from y: no stabilizing Q exists
    with pytest.raises(NotStabilizableError, match="detectable"):
        design_q(m.P_id, m.P_n, control.tf([1.0], [1.0, -10.0]), W2)


def test_allpass_inverse_model_makes_theorem1_cover_the_realized_loop():
    # A bi-proper non-minimum-phase nominal model with its unstable zero at 500 Hz, inside the
    # DO band of Table 2's W1. The realized DO inverts the mirrored model A/(gain B_s B_bar)
    # (eq. 16), so the Q-loop it really closes is P_r * B_us/B_bar, not P_r.
    import control

    from dostudy.errors import UnstableInverseError
    from dostudy.models import mirrored_model
    from dostudy.synthesis import theorem1_check

    s = control.tf("s")
    W1, W2 = table2_weights()
    wr = 2 * np.pi * 4000.0
    P_r = wr**2 / (s**2 + 2 * 0.03 * wr * s + wr**2)
    P_n = -(s - 2 * np.pi * 500.0) / (s + 2 * np.pi * 100.0)
    P_id = P_n * P_r
    realized = P_r * (P_n / mirrored_model(P_n))
    with pytest.raises(UnstableInverseError, match="inverse_model='allpass'"):
        design_q(P_id, P_n, W1, W2)  # refused by default: the exact inverse is unstable
    exact = design_q(P_id, P_n, W1, W2, allow_unstable_inverse=True)  # the paper's P = P_r
    aware = design_q(P_id, P_n, W1, W2, inverse_model="allpass")
    assert exact.theorem1.stable and aware.theorem1.stable  # each certified for its own plant
    assert not theorem1_check(realized, exact.Q).stable  # ... but the paper's Q fails the real loop
    assert theorem1_check(realized, aware.Q).stable
    # the price of the unstable zero in the band: a much larger guaranteed residual
    assert aware.gamma > 2 * exact.gamma
    with pytest.raises(InvalidParameterError, match="inverse_model"):
        design_q(P_id, P_n, W1, W2, inverse_model="mirror")


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_theorem1_check_is_strict_about_the_sign_of_the_abscissa():
    # eq. (11) with P = 1/(s + 1) and a static Q = q: (1 - q)(s + 1) + q = 0, pole -1/(1 - q)
    P = control.tf([1.0], [1.0, 1.0])
    for q, pole in ((3.0, 0.5), (0.5, -2.0), (5.0, 0.25), (-1.0, -0.5)):
        chk = theorem1_check(P, control.ss([], [], [], [[q]]))
        assert_allclose(chk.poles, [pole], rtol=1e-12)
        assert_allclose(chk.spectral_abscissa, pole, rtol=1e-12)
        assert chk.stable is (pole < 0)
    # the maps of Section 2.3 for the same loop: E = (1 - q)/(1 - q + q P), U = q P/(1 - q + q P)
    E, U = closed_loop_maps(P, control.ss([], [], [], [[0.5]]))
    w = np.geomspace(1e-2, 1e2, 20)
    p = 1 / (1j * w + 1)
    assert_allclose([complex(E(1j * wk)) for wk in w], 0.5 / (0.5 + 0.5 * p), rtol=1e-12)
    assert_allclose([complex(U(1j * wk)) for wk in w], 0.5 * p / (0.5 + 0.5 * p), rtol=1e-12)


# ---------------------------------------------------------------- the noise-aware design
def test_noise_aware_design_rolls_off_and_its_objective_is_rechecked():
    from dostudy.models.weights import sensor_noise_weight
    from dostudy.synthesis.fictitious import fictitious_plant
    from dostudy.synthesis.plant import generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    Wn = sensor_noise_weight(1e-2, 2.0e4, 100.0)
    qd = design_q(m.P_id, m.P_n, W1, W2, sensor_noise=Wn)
    assert qd.theorem1.stable and qd.sensor_noise is Wn
    # the paper's objective, rebuilt here from eq. (12) itself
    P = fictitious_plant(m.P_id, m.P_n)
    objective = hinf_norm(generalized_plant(P, W1, W2).lft(qd.Q))
    assert_allclose(qd.objective_gamma, objective, rtol=HINF_RTOL)
    # the design problem's norm bounds the w channel too: objective <= gamma
    assert qd.objective_gamma <= qd.gamma * (1 + HINF_RTOL)
    assert_allclose(qd.gamma, hinf_norm(qd.plant.lft(qd.Q)), rtol=HINF_RTOL)
    # Q rolls off: far below 0 dB at 1 MHz, where the paper-level Q keeps |Q| close to 1
    paper = design_q(m.P_id, m.P_n, W1, W2)
    w = 2 * np.pi * np.array([1e6, 1e8])
    q_noise = np.abs(control.frequency_response(qd.Q, w).magnitude).ravel()
    q_paper = np.abs(control.frequency_response(paper.Q, w).magnitude).ravel()
    assert np.all(q_noise < 0.1) and np.all(q_paper > 0.5)
    assert_allclose(paper.objective_gamma, paper.gamma, rtol=HINF_RTOL)
