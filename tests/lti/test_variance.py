"""``dostudy.lti.variance``: the stationary variance against the impulse response, realization-free."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dostudy.errors import InvalidParameterError
from dostudy.lti.variance import output_variance, white_noise_variance


def _impulse_energy(A, B, C, D, n=20000):
    # sum_k h[k]^2 with h[0] = D, h[k] = C A^(k-1) B: independent of the Lyapunov solver
    total = float(np.sum(D**2))
    x = B.copy()
    for _ in range(n):
        total += float(np.sum((C @ x) ** 2))
        x = A @ x
    return total


def _stable(seed, n, m):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 0.9 / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-12)
    return A, rng.standard_normal((n, m)), rng.standard_normal((1, n)), rng.standard_normal((1, m))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_variance_is_the_energy_of_the_impulse_response(seed):
    A, B, C, D = _stable(seed, 5, 2)
    assert_allclose(output_variance(A, B, C, D), _impulse_energy(A, B, C, D), rtol=1e-10)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), decades=st.floats(0.0, 6.0))
def test_variance_does_not_depend_on_the_realization(seed, decades):
    # a random rotation and state scalings over `decades` decades: the same model (a random
    # non-orthogonal T would change the problem itself by eps cond(T), not test the solver)
    A, B, C, D = _stable(seed, 4, 1)
    Q, _ = np.linalg.qr(np.random.default_rng(seed + 1).standard_normal((4, 4)))
    T = Q @ np.diag(10.0 ** np.linspace(0.0, decades, 4))
    Ti = np.linalg.inv(T)
    ref = output_variance(A, B, C, D)
    assert_allclose(output_variance(Ti @ A @ T, Ti @ B, C @ T, D), ref, rtol=1e-10)


def test_an_unstable_model_has_no_stationary_variance():
    assert output_variance([[1.0]], [[1.0]], [[1.0]], [[0.0]]) == math.inf  # an integrator
    assert output_variance([[-1.5]], [[1.0]], [[1.0]], [[0.0]]) == math.inf


def test_a_static_gain_is_its_square():
    assert output_variance(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[3.0, 4.0]]) == 25.0


def test_the_siso_wrapper_is_the_matrix_form():
    sys = control.ss([[0.5, 0.1], [0.0, -0.3]], [[1.0], [2.0]], [[1.0, -1.0]], [[0.2]], 1e-3)
    assert white_noise_variance(sys) == output_variance(sys.A, sys.B, sys.C, sys.D)


def test_bad_input_is_refused_with_what_to_do():
    with pytest.raises(InvalidParameterError, match="one output"):
        output_variance([[0.5]], [[1.0]], [[1.0], [2.0]], [[0.0], [0.0]])
    with pytest.raises(InvalidParameterError, match="inconsistent shapes"):
        output_variance([[0.5]], [[1.0, 1.0]], [[1.0]], [[0.0]])
    with pytest.raises(InvalidParameterError, match="discrete"):
        white_noise_variance(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(InvalidParameterError, match="SISO"):
        white_noise_variance(control.ss([[0.5]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]], 1.0))
