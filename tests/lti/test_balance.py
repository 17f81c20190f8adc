"""Tests of dostudy.lti.balance: the diagonal similarities keep the map and condition ``A``."""

import control
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal

from dostudy.lti.balance import balance_arrays, diagonal_balance, osborne_balance
from tests.frf import assert_same_frf


def test_balance_arrays_scales_by_powers_of_two():
    A = np.array([[-1.0, 1e6], [1e-6, -2.0]])
    B, C = np.array([[1.0], [1.0]]), np.array([[1.0, 1.0]])
    Ab, Bb, Cb, t = balance_arrays(A, B, C)
    assert_array_equal(np.log2(t), np.round(np.log2(t)))  # exact in floating point
    assert_array_equal(Ab, (A * t[None, :]) / t[:, None])
    assert np.max(np.abs(Ab)) < np.max(np.abs(A))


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
