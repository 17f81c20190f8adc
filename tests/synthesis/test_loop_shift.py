"""Tests of dostudy.synthesis.loop_shift: the one home of Q/(1 - Q) (eqs. 14, 21).

(``shift_controller``/``unshift_controller`` against the LMI route are tested in test_lmi.py.)
"""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import IllPosedError
from dostudy.synthesis.loop_shift import (
    shift_controller,
    shifted_q,
    shifted_q_polynomials,
    unshift_controller,
)


def fr(sys, w):
    """Frequency response of a SISO system at w [rad/s]."""
    return np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel()


def binomial_q(tau: float, order: int = 3) -> control.TransferFunction:
    """Stand-in Q filter ((order*tau s + 1)/(tau s + 1)^order), Q(0) = 1, strictly proper."""
    den = np.array([1.0])
    for _ in range(order):
        den = np.polymul(den, [tau, 1.0])
    return control.tf([order * tau, 1.0], den)


def test_shifted_q_formula_and_ill_posed():
    Q = binomial_q(0.01)
    Qs = shifted_q(Q)
    # from 1 rad/s: the double pole at s = 0 of Q/(1-Q) is realized as +-3.5e-6j (sqrt(eps)
    # splitting), which perturbs the response by (3.5e-6/w)^2 relative
    w = np.logspace(0, 4, 100)
    s_ = 1j * w
    tau = 0.01  # analytic: Q/(1-Q) = (3 tau s + 1) / (tau^2 s^2 (tau s + 3)) for the binomial Q
    assert_allclose(fr(Qs, w), (3 * tau * s_ + 1) / (tau**2 * s_**2 * (tau * s_ + 3)), rtol=1e-10, atol=0)
    assert Qs.nstates == 3
    with pytest.raises(IllPosedError, match=r"design a Q with Q\(inf\) != 1 \(e\.g\. strictly proper Q\)"):
        shifted_q(control.tf([1.0, 2.0], [1.0, 5.0]))  # Q(inf) = 1


def test_shifted_q_state_space_route_and_polynomials():
    # a state-space Q takes the loop shift with D22 = 1; same map as the polynomial route
    Q = binomial_q(0.01)
    w = np.logspace(0, 4, 100)
    q = fr(Q, w)
    assert_allclose(fr(shifted_q(control.ss(Q)), w), q / (1 - q), rtol=1e-8, atol=0)
    assert_allclose(fr(shift_controller(control.ss(Q), np.ones((1, 1))), w), q / (1 - q), rtol=1e-8, atol=0)
    # Q/(1 - Q) = N / (D - N): the subtraction keeps the exact double root at s = 0
    # (binomial Q with tau = 1/2: N = 1.5 s + 1, D = (s/2 + 1)^3, exact in binary)
    num, den = shifted_q_polynomials([1.5, 1.0], [0.125, 0.75, 1.5, 1.0])
    assert_allclose(num, [1.5, 1.0], rtol=0, atol=0)
    assert_allclose(den, [0.125, 0.75, 0.0, 0.0], rtol=0, atol=0)
    with pytest.raises(IllPosedError):
        shifted_q(control.ss([[-1.0]], [[1.0]], [[1.0]], [[1.0]]))


def test_unshift_inverts_shift():
    K = control.ss([[-3.0, 1.0], [0.0, -5.0]], [[1.0], [2.0]], [[1.0, 0.5]], [[0.3]])
    D22 = np.array([[0.7]])
    back = unshift_controller(shift_controller(K, D22), D22)
    w = np.logspace(-2, 3, 50)
    assert_allclose(fr(back, w), fr(K, w), rtol=1e-10, atol=0)


@pytest.mark.parametrize("as_state_space", [False, True])
def test_shifted_q_in_z_keeps_the_sample_time_and_is_q_over_1_minus_q(as_state_space):
    # one home for s and z: the discrete DO takes Q/(1 - Q) from here
    dt = 1 / 26.4e3
    Q_tf = control.tf([0.2, 0.1], [1.0, -0.9, 0.2], dt)
    Q = control.ss(Q_tf) if as_state_space else Q_tf
    Qs = shifted_q(Q)
    assert Qs.dt == dt and Qs.nstates == 2
    z = np.exp(1j * np.geomspace(10.0, np.pi / dt, 200) * dt)
    q = np.array([Q_tf(zz) for zz in z])
    assert_allclose([Qs(zz)[0, 0] if Qs(zz).ndim else Qs(zz) for zz in z], q / (1 - q), rtol=1e-12)


def test_shifted_q_in_z_refuses_a_non_causal_shift():
    with pytest.raises(IllPosedError, match="not causal"):
        shifted_q(control.tf([1.0, 0.5], [1.0, 0.1], 1e-3))  # Q(inf) = 1
