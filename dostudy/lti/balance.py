"""Diagonal balancing of state-space realizations: exact similarities that condition ``A``.

:func:`balance_arrays` (and :func:`diagonal_balance` for a system) is the one diagonal balancing of
dostudy: LAPACK's ``gebal`` scaling of ``A`` by powers of two (exact in floating point), used by
the frequency evaluator, the H-infinity norm, the variance, the Riccati route and the
realizations. :func:`osborne_balance` balances the rows of ``[A, B]`` against the columns of
``[A; C]`` (the cascade realizations of :mod:`.realize`).
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

__all__ = ["balance_arrays", "diagonal_balance", "osborne_balance"]


def balance_arrays(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(T^-1 A T, T^-1 B, C T, t)`` with ``T = diag(t)`` from :func:`scipy.linalg.matrix_balance`.

    The one diagonal balancing of dostudy (used by :func:`diagonal_balance`, the frequency
    evaluator, the H-infinity norm and the Riccati route).  The scalings are powers of 2, so
    the similarity is exact in floating point.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    if A.shape[0] == 0:
        return A, B, C, np.ones(0)
    _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Ti = 1.0 / sc
    return Ti[:, None] * A * sc[None, :], Ti[:, None] * B, C * sc[None, :], sc


def diagonal_balance(sys: control.StateSpace) -> control.StateSpace:
    """Diagonal similarity ``D^-1 A D`` by :func:`scipy.linalg.matrix_balance` (powers of 2: exact).

    Same input/output map and signal names; improves the conditioning of ``A`` for
    eigenvalues, frequency responses and discretization.

    Examples
    --------
    >>> import control
    >>> sys = control.ss([[-1.0, 1e6], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    >>> bool(abs(diagonal_balance(sys).A[0, 1]) < 1e6)
    True
    """
    if sys.nstates == 0:
        return sys
    A, B, C, _ = balance_arrays(sys.A, sys.B, sys.C)
    return control.ss(
        A,
        B,
        C,
        sys.D,
        inputs=sys.input_labels,
        outputs=sys.output_labels,
    )


def osborne_balance(A, B, C, *, sweeps: int = 20):
    """Diagonal similarity ``x = T x'`` equalizing the row and column norms of each state.

    Osborne-type balancing of the state part of ``[[A, B], [C, 0]]``: for each state
    ``i`` the off-diagonal norm of row ``i`` of ``[A, B]`` is made equal to that of
    column ``i`` of ``[A; C]``. The transfer function is unchanged.

    Returns
    -------
    A', B', C', t : numpy.ndarray
        ``A' = T^-1 A T``, ``B' = T^-1 B``, ``C' = C T`` with ``T = diag(t)``.
    """
    A = np.array(A, dtype=float)
    B = np.array(B, dtype=float)
    C = np.array(C, dtype=float)
    n = A.shape[0]
    t = np.ones(n)
    for _ in range(sweeps):
        changed = False
        for i in range(n):
            r = math.sqrt(float(np.sum(A[i, :] ** 2) - A[i, i] ** 2 + np.sum(B[i, :] ** 2)))
            c = math.sqrt(float(np.sum(A[:, i] ** 2) - A[i, i] ** 2 + np.sum(C[:, i] ** 2)))
            if r == 0.0 or c == 0.0:
                continue
            f = math.sqrt(r / c)
            if abs(math.log(f)) > 1e-3:
                changed = True
                # x_i = f x'_i: row i divided by f, column i multiplied by f
                A[i, :] /= f
                A[:, i] *= f
                B[i, :] /= f
                C[:, i] *= f
                t[i] *= f
        if not changed:
            break
    return A, B, C, t
