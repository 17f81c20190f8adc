"""Theorem 1 and the bound of eq. (12) certified by code independent of the library (tests/certificates.py).

The library's own certificate (``theorem1_check``, the verified gamma) is built on
``generalized_plant``, ``GeneralizedPlant.lft`` and ``hinf_norm``; these tests close the loop of
eq. (11) by hand and evaluate the weighted maps pointwise, so a defect shared by the synthesis
and its verification (a sign in eq. 12, a norm that under-reports) is caught here.
"""

import collections
import importlib.util
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, event, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import SynthesisError
from dostudy.models import ModelType, hdd_models, random_plant, sp_weight, table2_weights
from dostudy.synthesis.design import design_q
from tests.certificates import q_loop_poles, response, weighted_peak
from tests.scopes import MODULE

#: the verified gamma is hinf_norm's value: attained within 2 rtol (rtol = 1e-6) of the true norm
UPPER_RTOL = 3e-6
#: the dense grid plus golden-section search resolves the peak to better than this
LOWER_RTOL = 1e-5


@pytest.fixture(scope=MODULE)
def hdd():
    m = hdd_models()
    W1, W2 = table2_weights()
    return m, W1, W2, design_q(m.P_id, m.P_n, W1, W2)


def _p_of(P_id, P_n):
    # P = P_id / P_n from the models' own polynomials (not the library's fictitious plant)
    return lambda w: response(P_id, w) / response(P_n, w)


def test_hdd_theorem1_independently(hdd):
    m, _, _, d = hdd
    poles = q_loop_poles(m.P_r, d.Q)
    assert poles.size == 8  # two states of P_r, six of Q
    assert np.max(poles.real) < 0
    # the library's Theorem 1 poles are the same set
    lib = d.theorem1.poles
    for p in poles:
        assert np.min(np.abs(lib - p)) <= 1e-6 * max(1.0, abs(p))


def test_hdd_gamma_is_the_weighted_peak(hdd):
    m, W1, W2, d = hdd
    peak, w_peak = weighted_peak(_p_of(m.P_id, m.P_n), d.Q, W1, W2, 2 * np.pi * 1.0, 2 * np.pi * 1e6)
    assert peak <= d.gamma * (1 + UPPER_RTOL)  # gamma is a true bound of ||[W1 E; W2 U]||
    assert peak >= d.gamma * (1 - LOWER_RTOL)  # and attained: the verification does not over-report
    assert 2 * np.pi * 1.0 < w_peak < 2 * np.pi * 1e6


def test_hdd_pinned_gamma_independently(hdd):
    # sources: the optimum 3.0858 is the verified Riccati reference at eps = 1e-5
    # (data/benchmarks/synthesis.md; the LMI gamma_opt is 3.0859); design_q's default design,
    # with the stable-Q preference, is 3.0920 (notebook 02: "verified gamma 3.092"), which is
    # 0.20 % above the optimum (the unconstrained LMI design, 0.1 %, is pinned in test_lmi.py)
    m, W1, W2, d = hdd
    peak, _ = weighted_peak(_p_of(m.P_id, m.P_n), d.Q, W1, W2, 2 * np.pi * 1.0, 2 * np.pi * 1e6)
    assert_allclose(peak, 3.0920, rtol=1e-4)
    assert 3.0858 <= peak <= 3.0858 * (1 + 2.5e-3)


def _weights_for(lo=0.5, hi=50.0):
    # eq. (2) weights placed in the frequency range of the random models [rad/s]
    wb = np.sqrt(lo * hi) / (2 * np.pi)
    return sp_weight(0.0, -20.0, wb / 3, 1), sp_weight(-20.0, 0.0, 3 * wb, 1)


#: examples the synthesis could not solve, by reason (reported, never silently passed)
INFEASIBLE: collections.Counter = collections.Counter()


# no shrinking: a failure is reported with the first failing example, within the example budget
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(
    seed=st.integers(0, 2**31 - 1),
    mt=st.sampled_from(list(ModelType)),
    stable=st.booleans(),
    mismatch=st.booleans(),
)
def test_theorem1_property_independently(seed, mt, stable, mismatch):
    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, mt, stable=stable)
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True, order=2)
    if mismatch:
        # identified plant = nominal model with 10 % gain and 5 % pole errors, times P_r
        num, den = control.tfdata(P_n)
        den = np.poly(np.roots(den[0][0]) * 1.05)
        P_id = control.tf(1.1 * np.asarray(num[0][0]), den) * P_r
    else:
        P_id = P_n * P_r
    W1, W2 = _weights_for()
    try:
        # Theorem 1 concerns P = P_id P_n^-1 of every model type, also the unstable one a
        # non-minimum-phase P_n gives with the exact inverse (design_q refuses that DO by default)
        d = design_q(P_id, P_n, W1, W2, allow_unstable_inverse=True)
    except SynthesisError as exc:
        # only a mismatched unstable model may be numerically nearly singular (unstable poles and
        # zeros of P close together); every such case is counted and shown, none passes silently
        assert mismatch and not stable, f"unexpected synthesis failure ({mt}, stable={stable}): {exc}"
        reason = type(exc).__name__
        INFEASIBLE[reason] += 1
        event(f"synthesis failed: {reason}")
        assume(False)
    # Theorem 1 on the loop closed by hand with the library's own minimal P (its states are P's)
    poles = q_loop_poles(d.fictitious_plant, d.Q)
    assert np.max(poles.real) < 0, f"Theorem 1 violated: pole {poles[np.argmax(poles.real)]}"
    # the bound of eq. (12), with P evaluated from P_id and P_n themselves
    peak, _ = weighted_peak(_p_of(P_id, P_n), d.Q, W1, W2, 1e-3, 1e4, n=3000)
    assert peak <= d.gamma * (1 + UPPER_RTOL)
    assert peak >= d.gamma * (1 - 1e-4)
    assert d.gamma <= d.synthesis.gamma_solver * (1 + 1e-6)


def test_theorem1_property_infeasible_cases_are_few():
    # runs after the property test (file order): at most a fifth of its examples may be
    # infeasible, and the reasons are printed with -s
    total = sum(INFEASIBLE.values())
    print(f"infeasible examples of the Theorem 1 property test: {dict(INFEASIBLE)}")
    assert total <= 5, f"{total} of 25 examples infeasible: {dict(INFEASIBLE)}"


def test_certificates_detect_a_wrong_q(hdd):
    # the certificate itself can fail: a Q scaled by 1.5 breaks the bound the design reports
    m, W1, W2, d = hdd
    bad = control.ss(d.Q.A, d.Q.B, 1.5 * np.asarray(d.Q.C), 1.5 * np.asarray(d.Q.D))
    peak, _ = weighted_peak(_p_of(m.P_id, m.P_n), bad, W1, W2, 2 * np.pi * 1.0, 2 * np.pi * 1e6)
    assert peak > d.gamma * (1 + UPPER_RTOL)
    assert not math.isclose(peak, d.gamma, rel_tol=1e-3)


def test_q_loop_matrix_against_a_hand_case():
    # P = 1/(s + 1), Q = 2 (static): 1 - Q + Q P = (-s + 1)/(s + 1): pole at +1
    assert_allclose(q_loop_poles(control.tf([1.0], [1.0, 1.0]), 2.0).real, [1.0], rtol=1e-12)


HAVE_SLYCOT = importlib.util.find_spec("slycot") is not None


# the same property for the Riccati route of the one entry point (continuous time): Theorem 1 does
# not depend on how the H-infinity controller was found, only on its closed loop being stable
@pytest.mark.riccati
@pytest.mark.skipif(not HAVE_SLYCOT, reason="slycot not installed")
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(seed=st.integers(0, 2**31 - 1), mt=st.sampled_from(list(ModelType)), stable=st.booleans())
def test_theorem1_property_riccati_route(seed, mt, stable):
    from dostudy.synthesis import fictitious_plant, generalized_plant, hinfsyn

    rng = np.random.default_rng(seed)
    P_n = random_plant(rng, mt, stable=stable)
    P_r = random_plant(rng, ModelType.MP_STRICTLY_PROPER, stable=True, order=2)
    P_id = P_n * P_r
    W1, W2 = _weights_for()
    P = fictitious_plant(P_id, P_n)
    r = hinfsyn(generalized_plant(P, W1, W2), method="riccati")
    assert r.route in ("riccati", "riccati_regularized")
    poles = q_loop_poles(P, r.K)
    assert np.max(poles.real) < 0, f"Theorem 1 violated: pole {poles[np.argmax(poles.real)]}"
    peak, _ = weighted_peak(_p_of(P_id, P_n), r.K, W1, W2, 1e-3, 1e4, n=3000)
    assert peak <= r.verified_gamma * (1 + UPPER_RTOL)
