"""Checks of scalar and array arguments, shared by every layer (foundation, like :mod:`.errors`).

Each check returns the cleaned value or raises :class:`~dostudy.errors.InvalidParameterError`
with a message that names the argument and says what to give instead.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameterError

__all__ = ["check_finite", "check_positive", "check_int", "as_1d_finite", "frequency_grid"]


def check_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`InvalidParameterError` if it is NaN/inf.

    Examples
    --------
    >>> check_finite("gain", 2)
    2.0
    """
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise InvalidParameterError(f"{name} must be finite, got {v!r}")
    return v


def check_positive(name: str, value: float) -> float:
    """Return ``float(value)`` or raise if it is not a finite positive number."""
    v = check_finite(name, value)
    if v <= 0.0:
        raise InvalidParameterError(f"{name} must be > 0, got {v!r}")
    return v


def check_int(name: str, value) -> int:
    """Return ``int(value)`` for a true integer (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidParameterError(f"{name} must be an integer, got {value!r}")
    return int(value)


def as_1d_finite(name: str, values, *, dtype=float) -> np.ndarray:
    """Return ``values`` as a non-empty finite 1-D array or raise :class:`InvalidParameterError`."""
    try:
        arr = np.asarray(values, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a 1-D array of numbers: {exc}") from exc
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameterError(f"{name} must be a non-empty 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        n_bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise InvalidParameterError(
            f"{name} holds {n_bad} NaN/inf value(s): clip or drop them first "
            "(e.g. a magnitude of exactly 0 has -inf dB)"
        )
    return arr


def frequency_grid(freq, name: str = "freq_hz") -> np.ndarray:
    """Validate a strictly increasing, positive, finite frequency grid (any unit)."""
    f = as_1d_finite(name, freq)
    if np.any(f <= 0.0):
        raise InvalidParameterError(f"{name} must be > 0, got min {f.min():g}")
    if f.size > 1 and np.any(np.diff(f) <= 0.0):
        raise InvalidParameterError(f"{name} must be strictly increasing: sort the grid (np.sort) first")
    return f
