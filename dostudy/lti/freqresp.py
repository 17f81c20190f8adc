"""The one frequency-response evaluator of dostudy, in s and in z, and the continuous phase.

:class:`FrequencyEvaluator` evaluates a SISO model on the imaginary axis, ``L(j w)`` with
``w`` in [rad/s]: a state-space model by one linear solve ``(j w I - A) x = B`` per frequency
after a diagonal balance of ``A`` (no eigendecomposition: accurate for defective ``A``), a
transfer function in product (zero-pole) form.  :func:`freqresp` is the same for a single
call, and for a discrete model (sample time ``dt`` [s]) evaluates it on the unit circle,
``L(e^{j w dt})``, with the same ``w`` [rad/s].  Layers above convert [Hz] to [rad/s] with
``w = 2 pi f`` before calling it.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import InvalidParameterError, NotSISOError
from .balance import balance_arrays
from .convert import as_siso_tf, ss_matrices, tf_coefficients, time_base
from .sections import unit_circle_response

__all__ = ["FrequencyEvaluator", "freqresp", "phase_deg"]


class FrequencyEvaluator:
    """Accurate evaluation of a SISO continuous-time model at ``s = j w`` [rad/s].

    Attributes
    ----------
    kind : {"ss", "zpk"}
        How it evaluates.
    poles, zeros : numpy.ndarray
        Of the given realization / transfer function [rad/s].
    D : float
        ``L(j inf)`` (0 for a strictly proper transfer function).
    n : int
        Number of states (or the denominator degree).
    evals : int
        Number of frequencies evaluated so far.

    Examples
    --------
    >>> import control
    >>> ev = FrequencyEvaluator(control.tf([1.0], [1.0, 1.0]))
    >>> complex(ev(1.0)[0])
    (0.5-0.5j)
    """

    def __init__(self, sys) -> None:
        if isinstance(sys, control.StateSpace):
            as_siso_tf(sys, "L")  # validates SISO, finite, continuous
            A = np.asarray(sys.A, dtype=float)
            B = np.asarray(sys.B, dtype=float)
            C = np.asarray(sys.C, dtype=float)
            self.D = float(np.asarray(sys.D, dtype=float)[0, 0])
            self.n = A.shape[0]
            if self.n:
                A, B, C, _ = balance_arrays(A, B, C)
                # solved as is: an orthogonal (Hessenberg) similarity would mix the states and
                # cost up to 1e-4 relative accuracy where |L| is small (an interconnected servo
                # loop at 100 kHz); the diagonal balance is exact and keeps the structure
                self.H, self.Bh, self.Ch = A, B, C
                self.poles = np.linalg.eigvals(A)
                self.balanced = (A, B, C)
                try:
                    self.zeros = np.asarray(control.ss(A, B, C, [[self.D]]).zeros(), dtype=complex)
                except Exception:  # noqa: BLE001 - zeros only refine grids
                    self.zeros = np.array([], dtype=complex)
            else:
                self.poles = np.array([], dtype=complex)
                self.zeros = np.array([], dtype=complex)
            self.kind = "ss"
        else:
            tfm = as_siso_tf(sys, "L")
            num, den = tf_coefficients(tfm)
            d = (len(den) - 1) - (len(num) - 1)
            self.kind = "zpk"
            self.num, self.den = num, den
            self.zeros = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
            self.poles = np.roots(den) if len(den) > 1 else np.array([], dtype=complex)
            self.k = float(num[0] / den[0])
            self.D = self.k if d == 0 else 0.0
            self.relative_degree = d
            self.n = len(den) - 1
        self.evals = 0

    def __call__(self, w) -> np.ndarray:
        """``L(j w)`` for ``w`` [rad/s] (scalar or array; returns a 1-D complex array)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        self.evals += w.size
        s = 1j * w
        if self.kind == "zpk":
            h = np.full(s.shape, self.k, dtype=complex)
            for z in self.zeros:
                h = h * (s - z)
            for p in self.poles:
                h = h / (s - p)
            return h
        if self.n == 0:
            return np.full(s.shape, self.D, dtype=complex)
        out = np.empty(s.shape, dtype=complex)
        eye = np.eye(self.n)
        for start in range(0, s.size, 512):
            sl = slice(start, start + 512)
            M = s[sl, None, None] * eye[None] - self.H[None]
            rhs = np.broadcast_to(self.Bh, (M.shape[0],) + self.Bh.shape)
            X = np.linalg.solve(M, rhs)
            out[sl] = (self.Ch[None] @ X)[:, 0, 0] + self.D
        return out

    def dc_gain(self) -> complex:
        """``L(0)`` (``inf`` for a pole at the origin is the caller's to detect)."""
        if self.kind == "zpk":
            return complex(np.polyval(self.num, 0.0) / np.polyval(self.den, 0.0))
        if self.n == 0:
            return complex(self.D)
        A, B, C = self.balanced
        return complex((-C @ np.linalg.solve(A, B))[0, 0] + self.D)


def freqresp(sys, w) -> np.ndarray:
    """Complex frequency response of a SISO model at ``w`` [rad/s]: ``sys(j w)`` in continuous
    time, ``sys(e^{j w dt})`` for a discrete model of sample time ``dt`` [s].

    Returns an array of the shape of ``w``. A discrete state-space model is evaluated by one
    linear solve ``(z I - A) x = B`` per point, a discrete transfer function from its
    coefficients.

    Raises
    ------
    NotSISOError, ModelError, InvalidParameterError
        From :func:`dostudy.lti.convert.as_siso_tf`; ``dt=True`` (no sample time in seconds).

    Examples
    --------
    >>> import control, numpy as np
    >>> np.round(abs(freqresp(control.tf([1.0], [1.0, 1.0]), np.array([0.0, 1.0]))), 4)
    array([1.    , 0.7071])
    >>> # z / (z - 0.5) at w = 0 and at the Nyquist frequency pi/dt
    >>> np.round(freqresp(control.tf([1.0, 0.0], [1.0, -0.5], 0.1), np.array([0.0, np.pi / 0.1])).real, 4)
    array([2.    , 0.6667])
    """
    w_arr = np.asarray(w, dtype=float)
    dt = time_base(sys)
    if dt > 0.0:
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise NotSISOError(
                f"freqresp needs a SISO model, got {sys.noutputs} outputs x {sys.ninputs} inputs")
        z = np.exp(1j * w_arr.ravel() * dt)
        if isinstance(sys, control.StateSpace):
            h = unit_circle_response(*ss_matrices(sys), z)
        else:
            num, den = tf_coefficients(sys)
            h = np.polyval(num, z) / np.polyval(den, z)
        return h.reshape(w_arr.shape)
    return FrequencyEvaluator(sys)(w_arr.ravel()).reshape(w_arr.shape)


def _zpk(sys) -> tuple[np.ndarray, np.ndarray, float]:
    num, den = tf_coefficients(as_siso_tf(sys))
    z = np.roots(num) if len(num) > 1 else np.array([], dtype=complex)
    p = np.roots(den) if len(den) > 1 else np.array([], dtype=complex)
    return z, p, float(num[0] / den[0])


def _factor_angles(w: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """Sum over roots r of a branch-free angle of (j w - r), continuous in w >= 0.

    LHP root: ``atan2(w - Im r, -Re r)`` in (-pi/2, pi/2); RHP root: ``pi + atan2(Im r - w, Re r)``;
    root at the origin: ``pi/2`` (the ``w -> 0+`` limit).  Nonzero imaginary-axis roots jump by
    ``pi`` at ``w = Im r`` (inherent).
    """
    if roots.size == 0:
        return np.zeros_like(w)
    wc = w[..., None]
    re, im = roots.real, roots.imag
    lhp = np.arctan2(wc - im, -re)
    rhp = math.pi + np.arctan2(im - wc, re)
    origin = np.abs(roots) == 0
    ang = np.where(re > 0, rhp, lhp)
    ang = np.where(origin, math.pi / 2, ang)
    return np.sum(ang, axis=-1)


def phase_deg(sys, w) -> np.ndarray:
    """Continuous (unwrapped) phase [deg] of a SISO system at ``w`` [rad/s] >= 0.

    Computed as the sum of branch-free angles of the zero and pole factors (continuous in
    ``w``; no unwrapping of sampled data), so it is exact at any single frequency; ``w = 0``
    means the limit ``w -> 0+``.  Objects with their own ``phase_deg`` (a ``CompensatorSpec``)
    use it.
    """
    w = np.asarray(w, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidParameterError("frequencies must be finite and >= 0 [rad/s]")
    if hasattr(sys, "phase_deg"):  # e.g. a CompensatorSpec: its closed form
        return sys.phase_deg(w)
    z, p, k = _zpk(sys)
    ph = _factor_angles(w, z) - _factor_angles(w, p)
    if k < 0:
        ph = ph - math.pi
    return np.degrees(ph)
