"""The modulus margin ``r1 = min |1 + L| = 1 / ||S||_inf`` of a stable loop, exactly.

A frequency grid, even refined around the loop's roots, can step over a narrow dip of ``|1 + L|``;
the level-set H-infinity norm of the sensitivity ``S = 1 / (1 + L)`` cannot. Used by
:func:`~dostudy.lti.margins.loop_margins` for every stable loop.
"""

from __future__ import annotations

import math

import control
import numpy as np

from .hinfnorm import hinf_norm
from .realize import cascade_from_roots

__all__ = ["MODULUS_RTOL", "sensitivity_arrays", "modulus_margin_exact"]

#: Relative accuracy of the modulus margin ``r1 = 1 / ||S||_inf`` of a stable loop.
MODULUS_RTOL = 1e-9


def sensitivity_arrays(loop):
    """``(A, B, C, D)`` of ``S = 1 / (1 + L)`` (continuous), from the loop's own representation."""
    k = 1.0 + loop.D
    if loop.kind == "zpk":
        n = max(len(loop.num), len(loop.den))
        pad = lambda p: np.concatenate([np.zeros(n - len(p)), p])  # noqa: E731
        closed = pad(loop.den) + pad(loop.num)
        sys = cascade_from_roots(float(np.real(loop.den[0] / closed[0])) if len(loop.den) == n else 0.0,
                                 loop.poles, np.roots(closed))
        return (np.asarray(sys.A, float), np.asarray(sys.B, float), np.asarray(sys.C, float),
                np.asarray(sys.D, float))
    A, B, C = loop.balanced
    return A - B @ C / k, B / k, -C / k, np.array([[1.0 / k]])


def modulus_margin_exact(loop) -> tuple[float, float]:
    """``(1 / ||S||_inf, w*)`` of a stable loop; ``(inf, nan)`` when it cannot be formed."""
    if loop.kind != "zpk" and loop.n == 0:
        return math.inf, math.nan
    try:
        A, B, C, D = sensitivity_arrays(loop)
        norm, w = hinf_norm(control.ss(A, B, C, D), rtol=MODULUS_RTOL, return_frequency=True)
    except Exception:  # noqa: BLE001 - a failed norm leaves the grid value (a valid upper bound)
        return math.inf, math.nan
    if not (math.isfinite(norm) and norm > 0):
        return math.inf, math.nan
    return 1.0 / float(norm), float(w)
