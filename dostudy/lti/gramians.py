"""Factors of the controllability and observability Gramians: what the balanced realizations use.

:func:`gramian_factors` is the one place a Gramian of dostudy is computed; the square-root
balanced truncation of :func:`~dostudy.lti.realize.balanced_minimal` (minimal realizations, the
working realization of the synthesis) takes its Hankel singular values from these factors.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["gramian_factors"]


def _psd_factor(M: np.ndarray) -> np.ndarray:
    """``L`` with ``L L^T = M`` for a symmetric positive semidefinite ``M`` (negative rounding clipped)."""
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def _hammarling_factor(A: np.ndarray, B: np.ndarray, *, discrete: bool, transpose: bool):
    """Cholesky factor of a Gramian computed directly (Hammarling's method, SLICOT ``sb03od``).

    ``transpose=True``: ``U`` with ``U U^T = W``, ``A W A^T - W = -B B^T`` (discrete) or
    ``A W + W A^T = -B B^T``; ``transpose=False``: ``U`` with ``U^T U = W``, ``A^T W A - W = -B^T B``
    (``B`` then has the rows of an output matrix). ``None`` if slycot is missing or fails.
    """
    try:
        from slycot import sb03od
    except ImportError:
        return None
    n = A.shape[0]
    if transpose:  # op(B) = B^T: B is n x m, padded to n x max(m, n) as SLICOT's workspace wants
        Bp = np.hstack([B, np.zeros((n, max(0, n - B.shape[1])))])
        m = B.shape[1]
    else:  # op(B) = B: p x n, padded to max(p, n) rows
        Bp = np.vstack([B, np.zeros((max(0, n - B.shape[0]), n))])
        m = B.shape[0]
    try:
        U, scale, _ = sb03od(n, m, A.copy(), np.zeros((n, n)), Bp, "D" if discrete else "C",
                             fact="N", trans="T" if transpose else "N")
    except Exception:  # noqa: BLE001 - SLICOT error (not convergent/stable to its test): other route
        return None
    U = np.triu(np.asarray(U, dtype=float)[:n, :n]) / scale
    return U if np.all(np.isfinite(U)) else None


def gramian_factors(A, B, C, *, discrete: bool):
    """Factors ``(L_c, L_o)`` of the controllability and observability Gramians of a stable model.

    ``W_c = L_c L_c^T`` and ``W_o = L_o L_o^T``, where ``A W_c A^T - W_c + B B^T = 0`` and
    ``A^T W_o A - W_o + C^T C = 0`` in z (``A W_c + W_c A^T + B B^T = 0`` and its dual in s). The
    Hankel singular values are the singular values of ``L_o^T L_c``.

    The factors come from Hammarling's method (slycot's ``sb03od``), which computes them without
    forming the Gramians: a Hankel value far below the largest then keeps its relative accuracy.
    Factoring the solved Gramians instead (eigenvalues clipped at 0, the fallback when slycot is
    missing) loses every Hankel value below about ``sqrt(eps)`` of the largest, and differently on
    each BLAS kernel: the 12-state sampled HDD DO's values below 2e-3 of the largest moved by
    factors up to 5 between kernels, so its reduced order was 8 on one kernel and 12 on another
    (with Hammarling's factors the values agree to 3 digits on every kernel and the order is 8).
    ``None`` if no Gramian exists or it is not finite.
    """
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    Lc = _hammarling_factor(A, B, discrete=discrete, transpose=True)
    Uo = _hammarling_factor(A, C, discrete=discrete, transpose=False)
    if Lc is not None and Uo is not None:
        return Lc, Uo.T
    try:
        if discrete:
            Wc = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
            Wo = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
        else:
            Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
            Wo = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not (np.all(np.isfinite(Wc)) and np.all(np.isfinite(Wo))):
        return None
    return _psd_factor(Wc), _psd_factor(Wo)
