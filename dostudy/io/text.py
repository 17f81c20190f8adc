"""Numbers as the book prints them: a dash for what does not apply, a bound for rounding noise.

Two rules of the notebooks' tables, in one place: a value that is missing or not finite (a failed
design has no margins, an unstable loop no norm) is printed as a dash, never as ``nan``; and a
difference at the level of rounding is printed as the power of ten it stays below, because its
digits change from one BLAS kernel to the next while the bound does not.
"""

from __future__ import annotations

import math
from numbers import Real

from ..errors import InvalidParameterError

__all__ = ["DASH", "dash_or", "rounding_bound"]

#: What a table shows for a value that does not apply.
DASH = "–"


def dash_or(x, spec: str) -> str:
    """``format(x, spec)``, or :data:`DASH` when ``x`` is ``None`` or not finite.

    Examples
    --------
    >>> dash_or(0.58412, ".3f"), dash_or(float("nan"), ".3f"), dash_or(None, ".1f")
    ('0.584', '–', '–')
    """
    if x is None or not math.isfinite(float(x)):
        return DASH
    return format(x, spec)


def rounding_bound(x: Real) -> str:
    """A non-negative rounding-level quantity as ``"< 1e<k>"``, the least power of ten above it
    (``"0"`` for zero).

    Examples
    --------
    >>> rounding_bound(3.7e-7), rounding_bound(1e-9), rounding_bound(0.0)
    ('< 1e-6', '< 1e-8', '0')
    """
    x = float(x)
    if not math.isfinite(x) or x < 0:
        raise InvalidParameterError(f"rounding_bound needs a finite value >= 0, got {x!r}")
    return f"< 1e{math.floor(math.log10(x)) + 1}" if x > 0 else "0"
