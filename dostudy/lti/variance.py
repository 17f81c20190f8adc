"""Stationary variance of a discrete model driven by white noise: the one home of the discrete H2 norm.

For ``x[k+1] = A x[k] + B w[k]``, ``y[k] = C x[k] + D w[k]`` with ``w`` unit white noise (independent
components of variance 1 per sample), the stationary variance of the scalar output is

    var(y) = C X C^T + D D^T,   X = A X A^T + B B^T   (the discrete Lyapunov equation),

the squared H2 norm ``sum_k h[k]^2`` of the model. The HDD study's PES variance (the ZOH
discretization of a continuous loop, or the sampled loop itself) and the NSS benchmark's exact
NRPE (one equation per disturbance channel) are both this computation.

The state is first scaled by the exact diagonal balancing of dostudy
(:func:`~dostudy.lti.balance.balance_arrays`, powers of 2): a servo loop's states span many decades
([track], [track/s], controller states) and unscaled the Lyapunov solution of the NSS loop loses
about five digits (residual 1e-8 instead of 1e-15).
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from ..errors import InvalidParameterError
from .balance import balance_arrays
from .convert import is_discrete

__all__ = ["output_variance", "white_noise_variance"]


def output_variance(A, B, C, D) -> float:
    """``C X C^T + D D^T`` with ``X = A X A^T + B B^T``: the stationary variance of one output [y^2].

    Parameters
    ----------
    A, B, C, D : array_like
        A discrete model with one output (``C`` one row, ``D`` one row); ``w`` unit white.

    Returns
    -------
    float
        The variance per unit input variance; ``inf`` if ``A`` has an eigenvalue on or outside the
        unit circle (no stationary state).

    Raises
    ------
    InvalidParameterError
        ``C`` or ``D`` has more than one row, or the shapes do not match.

    Examples
    --------
    >>> round(output_variance([[0.5]], [[1.0]], [[1.0]], [[0.0]]), 12)  # 1 / (1 - 0.25)
    1.333333333333
    """
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    if C.shape[0] != 1 or D.shape[0] != 1:
        raise InvalidParameterError(
            f"output_variance needs one output (C and D with one row), got C {C.shape} and D {D.shape}; "
            "call it once per output row"
        )
    if n == 0:
        return float((D @ D.T)[0, 0])
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or B.shape[1] != D.shape[1]:
        raise InvalidParameterError(
            f"inconsistent shapes: A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}"
        )
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        return math.inf
    Ab, Bb, Cb, _ = balance_arrays(A, B, C)  # an exact similarity: the variance is unchanged
    # the bilinear (Cayley) route to a continuous Lyapunov equation solved by Bartels-Stewart, for
    # every size: scipy's default below 10 states is the Kronecker solve of (I - A (x) A), whose
    # conditioning collapses for poles near z = 1 (a loop sampled fast): on the HDD servo loop in
    # another realization of the same controller it was 11 % off (tests/studies/test_fronts.py)
    X = scipy.linalg.solve_discrete_lyapunov(Ab, Bb @ Bb.T, method="bilinear")
    return float((Cb @ X @ Cb.T + D @ D.T)[0, 0])


def white_noise_variance(sys) -> float:
    """Stationary variance of a discrete SISO model's output for a unit white input sequence [y^2].

    ``sum_k h[k]^2`` by :func:`output_variance` (``inf`` if the model is not stable).

    Raises
    ------
    InvalidParameterError
        ``sys`` is continuous (sample it first: the variance of a held white input depends on the
        hold) or not SISO.

    Examples
    --------
    >>> import control
    >>> round(white_noise_variance(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 1e-3)), 12)
    1.333333333333
    """
    if not is_discrete(sys):
        raise InvalidParameterError(
            "white_noise_variance needs a discrete model (dt > 0); sample a continuous one first "
            "(e.g. the ZOH discretization of the study's held white disturbance)"
        )
    S = control.ss(sys)
    if S.ninputs != 1 or S.noutputs != 1:
        raise InvalidParameterError(f"sys must be SISO, got {S.noutputs}x{S.ninputs}")
    return output_variance(S.A, S.B, S.C, S.D)
