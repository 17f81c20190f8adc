"""Exact second-order statistics of discrete LTI systems driven by unit white noise (test oracles).

For ``x+ = A x + B w``, ``y = C x + D w`` with independent unit-variance white inputs the stationary
autocovariance is ``r(0) = C X C^T + D D^T`` and ``r(t) = C A^(t-1) (A X C^T + B D^T)`` for
``t >= 1``, ``X`` the controllability Gramian (``X = A X A^T + B B^T``).  The sample variance of
``N`` samples of a Gaussian stationary process has the variance ``~ (2/N) sum_{t in Z} r(t)^2``
(Bartlett), and ``sum_{t >= 1} r(t)^2 = g^T W g`` with ``g = A X C^T + B D^T`` and ``W`` the
observability Gramian.  Independent systems whose outputs are summed are stacked block-diagonally.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg


def stack(systems):
    """Block-diagonal stack of ``(A, B, C, D)`` tuples with summed outputs and separate inputs."""
    A = linalg.block_diag(*[s[0] for s in systems])
    B = linalg.block_diag(*[s[1] for s in systems])
    C = np.hstack([s[2] for s in systems])
    D = np.hstack([s[3] for s in systems])
    return A, B, C, D


def variance_and_standard_error(systems, n_samples: int) -> tuple[float, float]:
    """Stationary output variance of the summed outputs and the standard error of its N-sample estimate."""
    A, B, C, D = stack(systems)
    # diagonal scaling first: unscaled, these stiff loops lose ~5 digits in the Lyapunov solution
    _, (s, _) = linalg.matrix_balance(A, permute=False, separate=True)
    A, B, C = A * (1.0 / s)[:, None] * s[None, :], B / s[:, None], C * s[None, :]
    X = linalg.solve_discrete_lyapunov(A, B @ B.T)
    r0 = float((C @ X @ C.T + D @ D.T)[0, 0])
    g = A @ X @ C.T + B @ D.T
    W = linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    sum_r2 = r0**2 + 2.0 * float((g.T @ W @ g)[0, 0])
    return r0, float(np.sqrt(2.0 * sum_r2 / n_samples))
