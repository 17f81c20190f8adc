"""``dostudy.lti.gramians``: Hankel values against the Hankel matrix of the impulse response."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from dostudy.lti.gramians import gramian_factors


def test_small_hankel_values_keep_their_relative_accuracy():
    # Hankel values spanning 13 decades (first-order terms with residues 1 ... 1e-11), in a random
    # realization; the reference is the SVD of the Hankel matrix of the impulse response, which
    # needs no Gramian. Factoring the solved Gramians got the 1.9e-8 value 2 % wrong and the
    # 2.2e-12 one 185x too large (so a reduction threshold between them cut a different number of
    # states on each BLAS kernel); Hammarling's factors keep them to 4e-9 and 1e-4
    A = np.diag([0.9, 0.6, 0.3, 0.1, -0.4])
    B = np.ones((5, 1))
    C = np.array([[1.0, 1e-3, 1e-6, 1e-9, 1e-11]])
    n_h = 400
    h = [float((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(2 * n_h)]
    hankel = np.array([h[i:i + n_h] for i in range(n_h)])
    ref = np.linalg.svd(hankel, compute_uv=False)[:5]
    T = np.random.default_rng(0).standard_normal((5, 5))
    Ti = np.linalg.inv(T)
    Lc, Lo = gramian_factors(Ti @ A @ T, Ti @ B, C @ T, discrete=True)
    hsv = np.linalg.svd(Lo.T @ Lc, compute_uv=False)
    assert_allclose(hsv[:3], ref[:3], rtol=1e-6, atol=0)  # down to 1.9e-8 of the largest
    assert_allclose(hsv[3], ref[3], rtol=1e-2, atol=0)  # 2.2e-12 of the largest
