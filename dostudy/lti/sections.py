"""Second-order sections of a discrete-time SISO state-space model: the one home of that computation.

Used by the ``"sos"`` method of :mod:`dostudy.simulation` and by the filter export of
:mod:`dostudy.io.export`.  Sections follow scipy's convention: one row
``[b0, b1, b2, 1, a1, a2]`` per section is

``H_i(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``

and the cascade is the product of the rows.

Method (:func:`cascade_sections`): poles ``eig(A)``, transmission zeros from the Rosenbrock
pencil, both made exact conjugate pairs; the real gain is the least-squares fit of the
pole-zero form to the exact frequency response on given unit-circle points; the sections come
from :func:`scipy.signal.zpk2sos` with ``pairing="nearest"``.  ``zpk2sos`` pads a missing
zero at ``z = 0``; a missing zero of the model is at ``z = infinity`` instead (a one-sample
delay), so each padded origin zero is moved to infinity by shifting that section's numerator
one sample right (``[b0, b1, 0] -> [0, b0, b1]``).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg, signal

__all__ = [
    "unit_circle_response",
    "pair_conjugates",
    "section_response",
    "cascade_response",
    "cascade_sections",
    "peak_scale_sections",
]

#: Generalized eigenvalues of the Rosenbrock pencil above this modulus are zeros at infinity.
INFINITE_ZERO = 1e8


#: Points per batched solve of :func:`unit_circle_response` (a few MB of work space: the batch of
#: ``n x n`` complex matrices then stays in cache; one 65536-point batch is 9 times slower).
RESPONSE_CHUNK = 512


def unit_circle_response(A, B, C, D, z: np.ndarray) -> np.ndarray:
    """``C (z I - A)^-1 B + D`` of a SISO state-space model at the complex points ``z``.

    One dense LU solve of ``(z I - A) x = B`` per point, :data:`RESPONSE_CHUNK` points per batch.
    The per-point solve is kept on purpose: its backward error is componentwise, so the exact zeros
    of ``A`` stay exact; a Schur-form evaluation (``O(n^2)`` per point) perturbs them and, around
    the double integrator of the benchmark's loops, is off by 1e-8 relative to the peak where this
    is off by 1e-15 (measured against exact rational arithmetic).
    """
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    z = np.asarray(z, dtype=complex)
    shape = z.shape
    z = z.ravel()
    n = A.shape[0] if A.size else 0
    if n == 0:
        return np.full(shape, D[0, 0], dtype=complex)
    diag = np.arange(n)
    chunk = min(RESPONSE_CHUNK, z.size)
    work = np.empty((chunk, n, n), dtype=complex)
    rhs = np.empty((chunk, n, 1), dtype=complex)
    out = np.empty(z.size, dtype=complex)
    for k in range(0, z.size, chunk):
        zz = z[k : k + chunk]
        M, r = work[: zz.size], rhs[: zz.size]
        M[:] = -A
        M[:, diag, diag] += zz[:, None]
        r[:] = B[:, :1]
        out[k : k + zz.size] = (C[:1] @ np.linalg.solve(M, r))[:, 0, 0]
    return (out + D[0, 0]).reshape(shape)


def pair_conjugates(r: np.ndarray) -> np.ndarray:
    """Make complex roots come in exact conjugate pairs (for :func:`scipy.signal.zpk2sos`).

    A root within ``1e-8 max(1, |r|)`` of the real axis is made real; every other root is paired
    with the remaining root nearest to its conjugate and both are replaced by their mean pair.
    """
    r = np.asarray(r, dtype=complex)
    out = []
    used = np.zeros(r.size, dtype=bool)
    for i in range(r.size):
        if used[i]:
            continue
        used[i] = True
        tol = 1e-8 * max(1.0, abs(r[i]))
        if abs(r[i].imag) <= tol:
            out.append(complex(r[i].real, 0.0))
            continue
        cand = np.flatnonzero(~used)
        if cand.size == 0:
            out.append(complex(r[i].real, 0.0))
            continue
        j = cand[np.argmin(np.abs(r[cand] - np.conj(r[i])))]
        used[j] = True
        mid = 0.5 * (r[i] + np.conj(r[j]))
        out += [mid, np.conj(mid)]
    return np.array(out, dtype=complex)


def section_response(row: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Response of one section ``[b0, b1, b2, a0, a1, a2]`` at the complex points ``z``."""
    w = 1.0 / np.asarray(z, dtype=complex)
    b0, b1, b2, a0, a1, a2 = (float(c) for c in row)
    return (b0 + w * (b1 + w * b2)) / (a0 + w * (a1 + w * a2))


def cascade_response(sos: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Response of the cascade ``prod_i H_i(z)`` at the complex points ``z``."""
    h = np.ones(np.shape(z), dtype=complex)
    for row in np.asarray(sos, dtype=float):
        h = h * section_response(row, z)
    return h


def _zeros_to_infinity(sos: np.ndarray, count: int) -> np.ndarray:
    """Move ``count`` zeros at ``z = 0`` (padded by zpk2sos) to ``z = infinity``, section by section."""
    sos = sos.copy()
    for _ in range(count):
        # a numerator b0 z^2 + b1 z + b2 has a root at 0 iff b2 == 0; z^-1 moves it to infinity
        rows = [i for i in range(sos.shape[0]) if sos[i, 2] == 0.0 and np.any(sos[i, :3] != 0.0)]
        i = rows[-1]  # zpk2sos pads the sections it builds last, which are first in the cascade
        sos[i, :3] = [0.0, sos[i, 0], sos[i, 1]]
    return sos


def cascade_sections(A, B, C, D, z: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """One cascade of second-order sections of the discrete SISO model ``(A, B, C, D)``.

    Parameters
    ----------
    A, B, C, D : array_like
        Discrete-time SISO state-space matrices (``n`` states, ``n >= 1``).
    z : numpy.ndarray
        Points of the unit circle (complex) where the gain is fitted.
    ref : numpy.ndarray
        The exact response of the model at ``z`` (e.g. :func:`unit_circle_response`).

    Returns
    -------
    numpy.ndarray
        Shape ``(ceil(n / 2), 6)``, rows ``[b0, b1, b2, 1, a1, a2]``, float64.  Pairing and
        order are those of ``zpk2sos(pairing="nearest")``: each pole pair, from the one
        nearest the unit circle on, takes the zeros nearest to it, and the section with the
        poles nearest the unit circle comes last.  The whole gain is in the first section.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    n = A.shape[0]
    poles = pair_conjugates(np.linalg.eigvals(A))
    Mp = np.block([[A, B], [C, D]])
    Np = np.zeros_like(Mp)
    Np[:n, :n] = np.eye(n)
    ev = linalg.eigvals(Mp, Np)
    zeros = pair_conjugates(ev[np.isfinite(ev) & (np.abs(ev) < INFINITE_ZERO)])
    g = np.ones_like(z, dtype=complex)
    for zz in zeros:
        g = g * (z - zz)
    for pp in poles:
        g = g / (z - pp)
    k = float(np.real(np.vdot(g, ref) / np.vdot(g, g)))
    sos = signal.zpk2sos(zeros, poles, k, pairing="nearest")
    return _zeros_to_infinity(sos, poles.size - zeros.size)


def peak_scale_sections(sos: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Move the gain between sections so that every partial cascade has unit peak gain on ``z``.

    For ``i < n``, section ``i``'s numerator is divided by the peak of ``|H_1 ... H_i|`` over the
    points ``z`` (after the earlier sections were scaled), so that the signal after each section
    but the last has the peak gain 1 from the input (the L-infinity scaling of Jackson, 1970);
    the last section takes the product of those factors, so the cascade is unchanged up to
    rounding.  A partial cascade with a zero or non-finite peak is left as it is.
    """
    sos = np.array(sos, dtype=float)
    running = np.ones(np.shape(z), dtype=complex)
    carried = 1.0
    for i in range(sos.shape[0] - 1):
        h = running * section_response(sos[i], z)
        peak = float(np.max(np.abs(h))) if h.size else 0.0
        if peak > 0.0 and np.isfinite(peak):
            sos[i, :3] /= peak
            carried *= peak
            h = h / peak
        running = h
    sos[-1, :3] *= carried
    return sos
