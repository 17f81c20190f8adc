"""The random synthesis problems of :mod:`dostudy.synthesis.examples`."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from dostudy.errors import InvalidParameterError
from dostudy.lti.hinfnorm import is_hurwitz
from dostudy.synthesis.examples import random_mixed_sensitivity, random_stable_mimo
from dostudy.synthesis.lmi.options import is_regular


@pytest.mark.parametrize(("n", "m"), [(3, 1), (8, 1), (9, 2), (30, 2), (31, 3), (64, 3)])
def test_sizes_channels_and_regularity(n, m):
    G = random_mixed_sensitivity(n)
    assert (G.n, G.ny, G.nu, G.nw) == (n, m, m, m)
    assert is_regular(G)
    assert_array_equal(G.D21, np.eye(m))


def test_reproducible_and_seeded():
    a, b, c = random_mixed_sensitivity(12), random_mixed_sensitivity(12), random_mixed_sensitivity(12, seed=1)
    assert_array_equal(a.A, b.A)
    assert not np.array_equal(a.A, c.A)


def test_the_random_model_is_stable_and_strictly_proper():
    for seed in range(5):
        G = random_stable_mimo(np.random.default_rng(seed), 7, 2)
        assert is_hurwitz(G.A) and not np.any(G.D)
        poles = np.abs(np.linalg.eigvals(G.A))
        assert np.all((poles >= 0.1 * (1 - 1e-9)) & (poles <= 10 * (1 + 1e-9)))


@pytest.mark.parametrize("bad", [2, 0, -4, 6.0, "6"])
def test_bad_sizes_are_refused(bad):
    with pytest.raises(InvalidParameterError, match="n_states"):
        random_mixed_sensitivity(bad)
