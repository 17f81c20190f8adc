"""Loop shifting: the one home of ``K (I - D22 K)^-1`` and of the DO factor ``Q/(1 - Q)``.

The generalized plant of eq. (12) has ``D22 = 1 - D_p``; the LMI and Riccati routes design the
controller ``Ks`` of the plant with ``D22 = 0`` and return ``K = Ks (I + D22 Ks)^-1``
(:func:`unshift_controller`).  The inverse map (:func:`shift_controller`) with ``D22 = 1`` is
``Q/(1 - Q)``, the factor of the realized DO (eqs. 14, 21), built by :func:`shifted_q`.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import IllPosedError, ReconstructionError
from ..lti.convert import as_siso_tf, ss_matrices, tf_coefficients
from ..lti.realize import companion_realization, realize

__all__ = ["WELLPOSED_TOL", "unshift_controller", "shift_controller", "shifted_q", "shifted_q_polynomials"]

#: ``|1 - Q(inf)|`` below this is treated as zero: ``Q/(1 - Q)`` is then improper (ill posed).
WELLPOSED_TOL = 1e-9


def unshift_controller(
    Ks: control.StateSpace, D22: np.ndarray, *, cond_limit: float = 1e12
) -> control.StateSpace:
    """``K = Ks (I + D22 Ks)^-1``: the controller of the plant with feedthrough ``D22``.

    An algebraic identity of the realization (the feedback ``y_s = y - D22 u`` closed through the
    feedthrough of ``Ks``), so it holds on any time base: ``K`` keeps the sample time of ``Ks``
    (continuous ``dt = 0`` or discrete ``dt > 0``).

    Raises
    ------
    ReconstructionError
        ``I + D_Ks D22`` is singular (the shifted loop is not well posed).
    """
    Ak, Bk, Ck, Dk = ss_matrices(Ks)
    D22 = np.asarray(D22, dtype=float).reshape(Ks.ninputs, Ks.noutputs)
    M = np.eye(Ks.noutputs) + Dk @ D22
    if np.linalg.cond(M) > cond_limit:
        raise ReconstructionError(
            "loop shifting failed: I + D_K D22 is singular; raise gamma or the suboptimality"
        )
    E = np.linalg.solve(M, np.eye(Ks.noutputs))
    A = Ak - Bk @ D22 @ E @ Ck
    B = Bk @ (np.eye(Ks.ninputs) - D22 @ E @ Dk)
    C = E @ Ck
    D = E @ Dk
    return control.ss(A, B, C, D, Ks.dt)


def shift_controller(
    K: control.StateSpace, D22: np.ndarray, *, cond_limit: float = 1e12
) -> control.StateSpace:
    """Inverse of :func:`unshift_controller`: ``Ks = K (I - D22 K)^-1``.

    For the HDD problem (``D22 = 1``) this is ``Q / (1 - Q)``, the DO factor of eq. (14).
    """
    return unshift_controller(K, -np.asarray(D22, dtype=float), cond_limit=cond_limit)


def shifted_q_polynomials(num, den) -> tuple[np.ndarray, np.ndarray]:
    """``(N, D - N)``: numerator and denominator of ``Q/(1 - Q)`` for ``Q = N/D`` (highest power first).

    The subtraction keeps exact zeros: a ``Q`` with ``Q(0) = 1`` gives a denominator with an
    exact root at ``s = 0``.

    Examples
    --------
    >>> shifted_q_polynomials([1.0], [1.0, 1.0])  # Q = 1/(s + 1): Q/(1 - Q) = 1/s
    (array([1.]), array([1., 0.]))
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    return num, np.polysub(den, num)


def shifted_q(Q, wellposed_tol: float = WELLPOSED_TOL) -> control.StateSpace:
    """``Q/(1 - Q)`` as a state-space system of the same order as ``Q`` (eq. 14), in s or in z.

    For ``Q = (A, B, C, D)``: ``Q/(1-Q) = (A + B C/(1-D), B/(1-D), C/(1-D), D/(1-D))``
    (positive feedback of ``Q`` around itself).  For a transfer function ``Q = N/D`` the
    polynomial form ``N/(D - N)`` is realized instead: the subtraction keeps exact zeros, so a
    ``Q`` with ``Q(0) = 1`` gives poles exactly at ``s = 0`` (in z: at ``z = 1``; the matrix route
    splits a double pole there by about ``sqrt(eps)`` times the scale of ``A``). Both are
    identities of the realization, so the result keeps the sample time of ``Q`` (the one home of
    ``Q/(1 - Q)`` for the continuous and the discrete DO).

    Raises
    ------
    IllPosedError
        ``|1 - Q(inf)| = |1 - D| <= wellposed_tol``: ``Q/(1 - Q)`` is improper (in z: not causal).

    Examples
    --------
    >>> import control
    >>> shifted_q(control.tf([0.5], [1.0, -0.5], 1e-3)).dt  # Q = 0.5/(z - 0.5): 0.5/(z - 1)
    0.001
    """
    dt = getattr(Q, "dt", 0) or 0
    if dt:
        as_siso_tf(Q, "Q", allow_discrete=True)  # validates SISO / finite
        Qs = Q if isinstance(Q, control.StateSpace) else companion_realization(Q)
    else:
        Qs = realize(Q, "Q")
    D = np.asarray(Qs.D, dtype=float)
    e = 1.0 - float(D[0, 0])
    if abs(e) <= wellposed_tol:
        kind = "not causal" if dt else "improper"
        raise IllPosedError(
            f"1 - Q(inf) = {e:.3e}: Q/(1 - Q) is {kind} and the DO is not well posed; "
            "design a Q with Q(inf) != 1 (e.g. strictly proper Q)"
        )
    if isinstance(Q, control.TransferFunction):
        out = companion_realization(control.tf(*shifted_q_polynomials(*tf_coefficients(Q))))
        return control.ss(out.A, out.B, out.C, out.D, dt) if dt else out
    # the state-space route is the loop shift of the synthesis with D22 = 1 (exact)
    return shift_controller(control.ss(Qs), np.ones((1, 1)), cond_limit=math.inf)
