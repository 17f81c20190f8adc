"""Tests of dostudy.lti.realize: well-scaled realizations and balancing."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.errors import ImproperModelError, InvalidParameterError
from dostudy.lti.realize import (
    cascade_realization,
    companion_realization,
    diagonal_balance,
    osborne_balance,
    realize,
)

W = np.geomspace(1e-2, 1e7, 300)


def freqresp(sys, w=W):
    return np.array([np.asarray(sys(1j * wk)).reshape(-1) for wk in w])


def assert_same_frf(a, b, w=W, rtol=1e-7):
    fa, fb = freqresp(a, w), freqresp(b, w)
    assert_allclose(fa, fb, rtol=rtol, atol=1e-12 * np.max(np.abs(fb)))


def test_realization_is_balanced_and_exact():
    sys = control.tf([3.0, 0.0, 7e8], [1.0, 30.0, 4e6]) * control.tf([1.0], [1.0, 5.0])
    r = cascade_realization(sys)
    assert r.nstates == 3
    assert_same_frf(r, sys)


def test_balance_keeps_transfer_function():
    rng = np.random.default_rng(3)
    A = np.diag([-1.0, -1e3, -1e5]) + np.triu(rng.normal(size=(3, 3)) * 1e3, 1)
    B = np.array([[1e4], [1.0], [1e-3]])
    C = np.array([[1e-4, 1.0, 1e5]])
    Ab, Bb, Cb, t = osborne_balance(A, B, C)
    assert_same_frf(control.ss(Ab, Bb, Cb, 0), control.ss(A, B, C, 0))
    assert_allclose(np.diag(t) @ Ab, A @ np.diag(t), rtol=1e-12, atol=1e-9)


def test_diagonal_balance_keeps_map_and_signal_names():
    sys = control.ss(
        [[-1.0, 1e6], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.5]], inputs=["d"], outputs=["y"]
    )
    bal = diagonal_balance(sys)
    assert bal.input_labels == ["d"] and bal.output_labels == ["y"]
    assert abs(bal.A[0, 1]) < 1e6
    assert_same_frf(bal, sys, w=np.geomspace(1e-2, 1e3, 50))


def test_companion_and_realize_forms():
    # the 14-decade coefficients of Q/(1-Q) for a 1 kHz filter stay exact in companion form
    wq = 2 * np.pi * 1000.0
    sys = control.tf([3 * wq**2, wq**3], [1.0, 3 * wq, 0.0, 0.0])
    assert_same_frf(companion_realization(sys), sys, w=np.geomspace(1.0, 1e6, 100), rtol=1e-9)
    for form in ("companion", "cascade"):
        assert_same_frf(realize(control.tf([1.0], [1.0, 2.0, 1.0]), form=form),
                        control.tf([1.0], [1.0, 2.0, 1.0]))
    with pytest.raises(InvalidParameterError, match="realization form"):
        realize(control.tf([1.0], [1.0, 1.0]), form="jordan")
    with pytest.raises(ImproperModelError):
        cascade_realization(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
