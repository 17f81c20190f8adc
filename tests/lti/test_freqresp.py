"""Tests of dostudy.lti.freqresp: the one frequency-response evaluator and the continuous phase."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, NotSISOError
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


def test_freqresp_of_a_discrete_model_is_its_unit_circle_response():
    # one evaluator for s and z: a discrete model at w [rad/s] is evaluated at z = e^{j w dt}
    dt = 1e-3
    Pz = control.tf([0.2, 0.1], [1.0, -1.2, 0.5], dt)
    w = np.geomspace(1.0, math.pi / dt, 50)
    ref = np.array([complex(Pz(np.exp(1j * wk * dt))) for wk in w])
    assert_allclose(freqresp(Pz, w), ref, rtol=1e-12, atol=0)
    assert_allclose(freqresp(control.ss(Pz), w), ref, rtol=1e-10, atol=0)
    assert freqresp(Pz, w.reshape(5, 10)).shape == (5, 10)
    # not the continuous response of the same coefficients
    assert not np.allclose(freqresp(control.tf([0.2, 0.1], [1.0, -1.2, 0.5]), w), ref)
    with pytest.raises(NotSISOError):
        freqresp(control.ss(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.zeros((2, 2)), dt), w)
    with pytest.raises(InvalidParameterError, match="dt=True"):
        freqresp(control.tf([1.0], [1.0, -0.5], True), w)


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


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_phase_of_rhp_poles_origin_roots_and_complex_pairs():
    # RHP pole pair at 1 +- 10j: each factor's angle is continuous (pi + atan2(Im r - w, Re r))
    w = np.array([0.0, 5.0, 10.0, 20.0, 1e3])
    P = control.tf([1.0], [1.0, -2.0, 101.0])
    z = 1.0 + 10.0j
    ang = (math.pi + np.arctan2(z.imag - w, z.real)) + (math.pi + np.arctan2(-z.imag - w, z.real))
    assert_allclose(phase_deg(P, w), -np.degrees(ang), rtol=1e-12, atol=1e-10)
    # at w = 0: 1/(s^2 - 2 s + 101) is positive real, the branch-free phase is -360 deg
    assert_allclose(phase_deg(P, [0.0]), [-360.0], atol=1e-10)
    # roots at the origin count pi/2 each, also at w = 0 (the w -> 0+ limit)
    assert_allclose(phase_deg(control.tf([1.0], [1.0, 0.0, 0.0]), [0.0, 3.0]), [-180.0, -180.0], atol=1e-12)
    assert_allclose(phase_deg(control.tf([1.0, 0.0], [1.0, 1.0]), [0.0, 1.0]), [90.0, 45.0], atol=1e-12)
    # an LHP pair at -1 +- 10j: -atan2(w - 10, 1) - atan2(w + 10, 1)
    Q = control.tf([101.0], [1.0, 2.0, 101.0])
    assert_allclose(phase_deg(Q, w), -np.degrees(np.arctan2(w - 10.0, 1.0) + np.arctan2(w + 10.0, 1.0)),
                    rtol=1e-12, atol=1e-10)
    # a static gain has phase 0 (positive) or -180 (negative); the shape of w is kept
    assert_allclose(phase_deg(control.tf([2.0], [1.0]), np.ones((2, 3))), np.zeros((2, 3)), atol=0)
    assert_allclose(phase_deg(control.tf([-2.0], [1.0]), [1.0]), [-180.0], atol=0)
    # a positive gain below 1 adds nothing: 0.5/(s + 1) has phase -45 deg at 1 rad/s
    assert_allclose(phase_deg(control.tf([0.5], [1.0, 1.0]), [0.0, 1.0]), [0.0, -45.0], atol=1e-12)
    with pytest.raises(InvalidParameterError, match="finite and >= 0"):
        phase_deg(P, [math.inf])


def test_phase_deg_uses_an_objects_own_phase():
    class Spec:
        def phase_deg(self, w):
            return np.full(np.shape(w), 12.5)

    assert_allclose(phase_deg(Spec(), [0.0, 1.0]), [12.5, 12.5], atol=0)


def test_dc_gain_of_each_kind():
    P = control.tf([2.0, 6.0], [4.0, 1.0, 8.0])  # L(0) = 6 / 8
    assert FrequencyEvaluator(P).kind == "zpk"
    assert FrequencyEvaluator(P).dc_gain() == pytest.approx(0.75, rel=1e-15)
    assert FrequencyEvaluator(control.ss(P)).dc_gain() == pytest.approx(0.75, rel=1e-12)
    # with a feedthrough: (s + 3)/(s + 1) -> 3 at dc, 1 at infinity
    ev = FrequencyEvaluator(control.ss(control.tf([1.0, 3.0], [1.0, 1.0])))
    assert ev.D == pytest.approx(1.0, rel=1e-14)
    assert ev.dc_gain() == pytest.approx(3.0, rel=1e-12)
    static = FrequencyEvaluator(control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-2.5]]))
    assert static.n == 0 and static.dc_gain() == -2.5
    assert_allclose(static(np.array([0.0, 1e3])), [-2.5, -2.5], atol=0)
    # a zpk evaluator: poles, zeros, relative degree, feedthrough only when biproper
    ev = FrequencyEvaluator(control.tf([3.0, 3.0], [1.0, 5.0, 6.0]))
    assert ev.relative_degree == 1 and ev.D == 0.0 and ev.k == 3.0 and ev.n == 2
    assert_allclose(np.sort(ev.poles.real), [-3.0, -2.0], rtol=1e-12)
    assert_allclose(ev.zeros, [-1.0], rtol=1e-12)
    assert FrequencyEvaluator(control.tf([4.0, 1.0], [2.0, 1.0])).D == 2.0


def test_state_space_evaluation_in_blocks_of_512():
    # more than 512 frequencies: the blocked solve must cover every one
    P = control.tf([1.0, 2.0], [1.0, 0.5, 25.0])
    w = np.geomspace(1e-2, 1e3, 1300)
    ref = np.array([complex(P(1j * wk)) for wk in w])
    assert_allclose(freqresp(control.ss(P), w), ref, rtol=1e-10, atol=0)


def test_evaluator_dtype_zeros_and_the_open_loop_origin_cluster():
    from dostudy.errors import IllPosedError
    from dostudy.lti.margins import OpenLoop

    static = FrequencyEvaluator(control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]]))
    assert static(np.array([1.0, 2.0])).dtype == complex
    assert static.kind == "ss" and static.poles.size == 0 and static.zeros.size == 0
    assert FrequencyEvaluator(control.ss(control.tf([1.0], [1.0, 1.0]))).kind == "ss"
    # the zeros of a state-space model (used to refine grids): s = -5 and s = -30
    P = control.tf([1.0, 35.0, 150.0], [1.0, 6.0, 11.0, 6.0])
    ev = FrequencyEvaluator(control.ss(P))
    assert_allclose(np.sort(ev.zeros.real), [-30.0, -5.0], rtol=1e-9)
    assert_allclose(np.sort(ev.poles.real), [-3.0, -2.0, -1.0], rtol=1e-9)
    # poles at 1e-3 and 1e3 (ratio 1e-6 > origin_tol 1e-7): no pole at the origin, L(0) = 1
    lo = OpenLoop(control.tf([1.0], [1.0, 1e3 + 1e-3, 1.0]))
    assert not np.any(lo.pole_at_origin)
    assert lo.dc_value() == pytest.approx(1.0, rel=1e-9)
    # a pole at 1e-11 next to one at 10 is an integrator; L(0) is then None
    li = OpenLoop(control.tf([1.0], [1.0, 10.0 + 1e-11, 1e-10]))
    assert np.sum(li.pole_at_origin) == 1 and li.dc_value() is None
    with pytest.raises(InvalidParameterError, match="L is identically zero: no Nyquist curve to judge"):
        OpenLoop(control.tf([0.0], [1.0, 1.0]))
    with pytest.raises(InvalidParameterError, match="L is identically zero"):
        OpenLoop(control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.0]]))
    with pytest.raises(IllPosedError, match=r"1 \+ L\(inf\) = 0: the feedback loop 1/\(1 \+ L\)"):
        OpenLoop(control.tf([-1.0, 0.0], [1.0, 1.0])).closed_loop_poles()
