"""Tests of dostudy.lti.convert: validated SISO transfer functions and state-space models."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError, ModelError, NotSISOError, TimeBaseError
from dostudy.lti.convert import (
    as_siso_tf,
    as_ss,
    check_time_bases,
    is_discrete,
    relative_degree,
    ss_matrices,
    tf_coefficients,
)


def test_bad_models():
    with pytest.raises(NotSISOError, match="SISO"):
        as_siso_tf(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(InvalidParameterError, match="NaN"):
        as_siso_tf(control.tf([1.0, float("nan")], [1.0, 2.0]))
    with pytest.raises(NotSISOError):
        as_siso_tf("not a system")
    with pytest.raises(ModelError, match="continuous-time"):
        as_siso_tf(control.tf([1.0], [1.0, 0.5], 0.1))


def test_relative_degree():
    assert relative_degree(control.ss(-1.0, 1.0, 1.0, 0.0)) == 1
    assert relative_degree(control.tf([1.0, 2.0], [1.0, 3.0])) == 0
    assert relative_degree(control.tf([1.0, 0.0, 0.0], [1.0, 3.0])) == -1
    with pytest.raises(InvalidParameterError, match="zero transfer function"):
        relative_degree(control.tf([0.0], [1.0, 1.0]))


def test_coefficients_keep_every_decade():
    # the HDD polynomials span 14 decades: no relative threshold may trim a leading term
    num, den = tf_coefficients(control.tf([1e-3, 2.7e14], [1.0, 1e-9, 2.7e14]))
    assert_allclose(num, [1e-3, 2.7e14], rtol=0, atol=0)
    assert_allclose(den, [1.0, 1e-9, 2.7e14], rtol=0, atol=0)
    # a state-space model converts to the same transfer function (round-off terms dropped)
    P = control.tf([3.0], [1.0, 2.0, 5.0])
    num, den = tf_coefficients(as_siso_tf(control.ss(P)))
    assert_allclose(num / den[0], [3.0], rtol=1e-12, atol=0)
    assert_allclose(den / den[0], [1.0, 2.0, 5.0], rtol=1e-12, atol=0)


def test_as_ss_and_matrices():
    P = control.tf([1.0], [1.0, 1.0])
    assert as_ss(P, siso=True).nstates == 1
    with pytest.raises(NotSISOError):
        as_ss(control.rss(2, 2, 1), siso=True)
    with pytest.raises(ModelError, match="continuous-time"):
        as_ss(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    with pytest.raises(InvalidParameterError, match="NaN"):
        as_ss(control.ss([[-1.0]], [[np.nan]], [[1.0]], [[0.0]]))
    static = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, 2.0]])
    A, B, C, D = ss_matrices(static)
    assert A.shape == (0, 0) and B.shape == (0, 2) and C.shape == (1, 0) and D.shape == (1, 2)


# --- mutation-testing survivors (data/benchmarks/mutation.md) ---


def test_roundoff_trim_is_judged_at_the_pole_scale():
    from dostudy.lti.convert import _trim_roundoff

    # poles at 1e4 rad/s (w0 = sqrt(1e8 / 1) = 1e4): a leading 1e-7 s term weighs 1e-3 against 1e8, dropped
    den = np.array([1.0, 2e4, 1e8])
    np.testing.assert_array_equal(_trim_roundoff(np.array([1e-7, 1e8]), den), [1e8])
    # a real zero at -1e8 rad/s weighs 1e4 against 1e8: kept
    np.testing.assert_array_equal(_trim_roundoff(np.array([1.0, 1e8]), den), [1.0, 1e8])
    # a first-order denominator: w0 = 5
    np.testing.assert_array_equal(_trim_roundoff(np.array([1e-12, 1.0]), np.array([1.0, 5.0])), [1.0])
    np.testing.assert_array_equal(_trim_roundoff(np.array([1e-9, 1.0]), np.array([1.0, 5.0])), [1e-9, 1.0])


def test_is_discrete_is_the_one_time_domain_test():
    assert not is_discrete(control.tf([1.0], [1.0, 1.0]))
    assert is_discrete(control.tf([1.0], [1.0, -0.5], 1e-3))
    assert is_discrete(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True))  # dt=True: unspecified
    assert not is_discrete(3.0)


def test_models_on_two_time_bases_are_refused_with_both_named():
    cont, disc = control.tf([1.0], [1.0, 1.0]), control.tf([1.0], [1.0, -0.5], 1e-3)
    assert check_time_bases(P=disc, C=control.tf([2.0], [1.0, 0.0], 1e-3), Q=None) == 1e-3
    both = r"C is continuous-time \(dt = 0\) but P is discrete-time with dt = 0.001"
    with pytest.raises(TimeBaseError, match=both):
        check_time_bases(P=disc, C=cont)
    with pytest.raises(TimeBaseError, match="dt = 0.002"):
        check_time_bases(P=disc, C=control.tf([1.0], [1.0, -0.5], 2e-3))
