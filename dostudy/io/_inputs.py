"""Validation of what the writers and figures are given: frequency grids [Hz] and responses.

Private to :mod:`dostudy.io`; the evaluation itself is :func:`dostudy.lti.freqresp.freqresp`.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import InvalidParameterError
from ..lti.freqresp import freqresp
from ..validation import as_1d_finite, frequency_grid

__all__ = ["as_1d_finite", "frequency_grid", "frequency_response"]


def frequency_response(sys_or_values, freq_hz: np.ndarray, name: str) -> np.ndarray:
    """Complex response of a SISO system at ``s = j 2 pi f`` (``f`` in [Hz]), or given values checked.

    Raises
    ------
    InvalidParameterError
        The system is not SISO LTI, the array length does not match, or the response is not
        finite (a pole on the grid).
    """
    if isinstance(sys_or_values, control.LTI):
        if sys_or_values.ninputs != 1 or sys_or_values.noutputs != 1:
            raise InvalidParameterError(
                f"{name} must be SISO, got {sys_or_values.noutputs} outputs x {sys_or_values.ninputs} inputs"
            )
        if not sys_or_values.isctime():
            raise InvalidParameterError(f"{name} must be a continuous-time system (dt=0)")
        h = freqresp(sys_or_values, 2.0 * math.pi * np.asarray(freq_hz, dtype=float))
    else:
        try:
            h = np.asarray(sys_or_values, dtype=complex)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(
                f"{name} must be a SISO control.LTI or an array of complex responses, "
                f"got {type(sys_or_values).__name__}"
            ) from exc
        if h.ndim != 1 or h.shape != freq_hz.shape:
            raise InvalidParameterError(
                f"{name}: response of shape {h.shape} does not match {freq_hz.size} frequencies"
            )
    if not np.all(np.isfinite(h)):
        raise InvalidParameterError(
            f"{name}: the frequency response is not finite on the grid (a pole at j2πf?): shift the grid"
        )
    return h
