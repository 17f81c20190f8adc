"""``lti.sections.unit_circle_response``: the batched evaluation equals one solve per point."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dostudy.lti import sections
from dostudy.lti.sections import unit_circle_response


def _per_point(A, B, C, D, z):
    return np.array([(C @ np.linalg.solve(zz * np.eye(A.shape[0]) - A, B))[0, 0] + D[0, 0] for zz in z])


@pytest.mark.parametrize("points", [1, sections.RESPONSE_CHUNK - 1, sections.RESPONSE_CHUNK + 1, 1500])
def test_batches_equal_one_solve_per_point(points):
    rng = np.random.default_rng(points)
    n = 9
    A = rng.normal(size=(n, n)) / (2 * np.sqrt(n))
    B, C, D = rng.normal(size=(n, 1)), rng.normal(size=(1, n)), rng.normal(size=(1, 1))
    z = np.exp(1j * rng.uniform(0, np.pi, points))
    # the same LU per point: equal to rounding, whatever the batch boundaries
    assert_allclose(unit_circle_response(A, B, C, D, z), _per_point(A, B, C, D, z), rtol=1e-13, atol=0)


def test_shape_is_kept_and_a_static_gain_is_constant():
    z = np.exp(1j * np.linspace(0.1, 3.0, 12)).reshape(3, 4)
    h = unit_circle_response([[0.5]], [[1.0]], [[2.0]], [[0.25]], z)
    assert h.shape == (3, 4)
    assert_allclose(h, 2.0 / (z - 0.5) + 0.25, rtol=1e-14)
    empty = unit_circle_response(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[3.0]], z)
    assert_allclose(empty, 3.0)


def test_a_double_integrator_is_exact_at_low_frequency():
    # a Jordan block at z = 1 (the benchmark's rigid body), where |h| grows as 1/theta^2
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B, C, D = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    z = np.exp(1j * np.geomspace(1e-5, 1e-2, 50))
    assert_allclose(unit_circle_response(A, B, C, D, z), 1.0 / (z - 1.0) ** 2, rtol=1e-11)


def test_a_point_on_a_pole_raises():
    with pytest.raises(np.linalg.LinAlgError):
        unit_circle_response([[1.0]], [[1.0]], [[1.0]], [[0.0]], np.array([1.0 + 0j]))
