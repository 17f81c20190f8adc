"""Reproducible synthesis problems for tests and benchmarks: random S/KS mixed-sensitivity plants.

:func:`random_mixed_sensitivity` is the family of random problems the synthesis routes are
compared on (``benchmarks/synthesis_bench.py``, the structured interior-point tests): a random
stable ``m x m`` plant with a first-order sensitivity weight and a constant control weight,
assembled by :func:`control.augw` (python-control's construction, independent of
:func:`~dostudy.synthesis.plant.generalized_plant`).
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.linalg

from ..errors import InvalidParameterError
from .plant import GeneralizedPlant

__all__ = ["random_stable_mimo", "random_mixed_sensitivity"]


def random_stable_mimo(rng: np.random.Generator, n: int, m: int) -> control.StateSpace:
    """Random stable, strictly proper ``m x m`` model of order ``n``.

    Block-diagonal real and complex modes with ``|pole|`` log-uniform in [0.1, 10] rad/s and
    damping uniform in [0.2, 0.9] (a complex pair with probability 0.6 while two states are left),
    then a random orthogonal change of coordinates; ``B`` and ``C`` standard normal.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream (consumed).
    n, m : int
        Order and number of inputs and outputs.

    Returns
    -------
    control.StateSpace
        Continuous time, ``D = 0``.
    """
    blocks = []
    k = 0
    while k < n:
        wn = 10 ** rng.uniform(-1, 1)
        if n - k >= 2 and rng.random() < 0.6:
            z = rng.uniform(0.2, 0.9)
            re, im = -z * wn, wn * math.sqrt(1 - z * z)
            blocks.append(np.array([[re, im], [-im, re]]))
            k += 2
        else:
            blocks.append(np.array([[-wn]]))
            k += 1
    A = scipy.linalg.block_diag(*blocks)
    Qm, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Qm.T @ A @ Qm
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((m, n))
    return control.ss(A, B, C, np.zeros((m, m)))


def random_mixed_sensitivity(n_states: int, seed: int = 0) -> GeneralizedPlant:
    """Random S/KS mixed-sensitivity generalized plant of ``n_states`` states (reproducible).

    ``m = 1`` channel for ``n_states <= 8``, 2 for ``<= 30``, else 3; ``G`` =
    :func:`random_stable_mimo` of order ``n_states - m`` from ``numpy.random.default_rng(seed +
    n_states)``; ``W1 = (s/2 + 0.05) / (s + 5e-4) I`` (``M = 2``, ``w_B = 0.05 rad/s``,
    ``A = 1e-2``), ``W2 = 0.1 I``; :func:`control.augw` (``y = w - G u``), so ``D12 = [0; 0.1 I]``
    and ``D21 = I``: a regular problem.

    Parameters
    ----------
    n_states : int
        State count, at least 3.
    seed : int
        Offset of the random stream.

    Returns
    -------
    GeneralizedPlant
        ``ny = nu = m``.

    Raises
    ------
    InvalidParameterError
        ``n_states < 3``.

    Examples
    --------
    >>> from dostudy.synthesis.examples import random_mixed_sensitivity
    >>> G = random_mixed_sensitivity(12)
    >>> G.n, G.ny, G.nu
    (12, 2, 2)
    """
    if not isinstance(n_states, (int, np.integer)) or n_states < 3:
        raise InvalidParameterError(f"n_states must be an integer >= 3, got {n_states!r}")
    m = 1 if n_states <= 8 else (2 if n_states <= 30 else 3)
    rng = np.random.default_rng(seed + n_states)
    G = random_stable_mimo(rng, n_states - m, m)
    s = control.tf([1, 0], [1])
    w1 = (s / 2 + 0.05) / (s + 0.05 * 1e-2)
    W1 = control.append(*[control.ss(w1)] * m) if m > 1 else control.ss(w1)
    W2 = control.ss([], [], [], 0.1 * np.eye(m))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # inside control.augw
        P = control.augw(G, W1, W2)
    return GeneralizedPlant.from_ss(P, nmeas=m, ncon=m)
