"""Discrete time in the unit circle: the sample time, Schur stability, unit-circle gains, the
bilinear map.

:func:`sample_time` reads ``dt`` (``dt=True``, python-control's "unspecified", is taken as 1 s);
:func:`spectral_radius`, :func:`is_schur` and :func:`equivalent_abscissa` are the discrete
counterparts of the spectral abscissa and the Hurwitz test; :func:`sigma_max_unit_circle` is
``sigma_max(G(e^{j theta}))``; :func:`cayley_to_continuous` is the exact bilinear map that sends the
unit circle onto the imaginary axis (``Gc(j w) = G(e^{j theta})``). The H-infinity norm of a
discrete system is :func:`dostudy.lti.hinfnorm.hinf_norm`, which uses them.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import InvalidParameterError, ModelError

__all__ = [
    "sigma_max_unit_circle",
    "cayley_to_continuous",
    "spectral_radius",
    "is_schur",
    "equivalent_abscissa",
    "sample_time",
]

def sample_time(sys) -> float:
    """Sample time [s] of a discrete-time python-control system (``dt=True`` -> 1.0).

    Raises
    ------
    ModelError
        ``sys`` is not a python-control LTI system or is continuous-time (``dt`` 0 or None).
    """
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ModelError(f"sys must be a control.StateSpace or TransferFunction, got {type(sys).__name__}")
    dt = sys.dt
    if dt is True:
        return 1.0
    if dt is None or dt is False or dt == 0:
        raise ModelError(f"sys must be discrete-time (dt > 0 or dt=True), got dt={dt!r}")
    dt = float(dt)
    if not (dt > 0 and math.isfinite(dt)):
        raise ModelError(f"sample time must be finite and > 0, got dt={dt!r}")
    return dt


def spectral_radius(A) -> float:
    """Largest eigenvalue modulus of ``A``; 0 for an empty matrix."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return 0.0
    if not np.all(np.isfinite(A)):
        raise InvalidParameterError("matrix contains NaN or inf; give a finite matrix")
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def is_schur(A, *, margin: float = 0.0) -> bool:
    """True iff every eigenvalue of ``A`` has modulus ``< 1 - margin`` (stable in the unit circle).

    Parameters
    ----------
    A : array_like
        Square state matrix of a discrete-time system (an empty matrix is Schur).
    margin : float
        Required distance to the unit circle, ``0 <= margin < 1``.

    Examples
    --------
    >>> is_schur([[0.5, 10.0], [0.0, -0.9]]), is_schur([[0.5, 10.0], [0.0, -0.9]], margin=0.2)
    (True, False)
    """
    if not (0.0 <= margin < 1.0):
        raise InvalidParameterError(f"margin must be in [0, 1), got {margin!r}")
    return spectral_radius(A) < 1.0 - margin


def equivalent_abscissa(rho: float, dt: float) -> float:
    """``ln(rho) / dt`` [rad/s]: the largest real part of ``s = ln(z) / dt`` over poles of modulus ``<= rho``.

    The continuous-time decay rate equivalent to a discrete spectral radius ``rho`` at sample time
    ``dt`` [s]: negative iff ``rho < 1``, ``-inf`` for ``rho = 0`` (every pole at the origin).

    Examples
    --------
    >>> round(equivalent_abscissa(0.5, 0.1), 6), equivalent_abscissa(1.0, 0.1), equivalent_abscissa(0.0, 0.1)
    (-6.931472, 0.0, -inf)
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidParameterError(f"dt must be finite and > 0, got {dt!r}")
    if not (rho >= 0 and math.isfinite(rho)):
        raise InvalidParameterError(f"rho must be finite and >= 0, got {rho!r}")
    return -math.inf if rho == 0.0 else math.log(rho) / dt


def sigma_max_unit_circle(A, B, C, D, thetas) -> np.ndarray:
    """Largest singular value of ``G(e^{j theta}) = C (e^{j theta} I - A)^-1 B + D``.

    ``theta`` in [rad/sample] (any shape; the result has the same shape).
    """
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    out = np.empty(thetas.shape)
    if n == 0:
        out[:] = np.linalg.norm(D, 2) if D.size else 0.0
        return out
    eye = np.eye(n)
    z = np.exp(1j * thetas.ravel())
    flat = out.reshape(-1)
    for start in range(0, z.size, 1024):
        zz = z[start : start + 1024]
        M = zz[:, None, None] * eye[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(B, (zz.size,) + B.shape))
        G = C[None] @ X + D[None]
        flat[start : start + zz.size] = np.linalg.svd(G, compute_uv=False)[:, 0]
    return out


def cayley_to_continuous(A, B, C, D, *, infinity: int = -1):
    """Continuous ``(Ac, Bc, Cc, Dc)`` with ``Gc(j w) = G(e^{j theta})`` exactly.

    ``infinity=-1``: ``z = (1 + s)/(1 - s)``, ``theta = 2 atan(w)`` (``z = -1`` <-> ``s = inf``).
    ``infinity=+1``: the same map applied to ``G(-z)``, ``theta = pi - 2 atan(w)`` for the
    conjugate-symmetric folding to ``[0, pi]`` (``z = +1`` <-> ``s = inf``).

    Raises
    ------
    ModelError
        ``A`` has the eigenvalue ``infinity`` (``A - infinity I`` singular).
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    if infinity not in (-1, 1):
        raise InvalidParameterError(f"infinity must be -1 or +1, got {infinity!r}")
    if infinity == 1:
        A, C = -A, -C
    n = A.shape[0]
    F = A + np.eye(n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)  # singular F: reported below
        lu = scipy.linalg.lu_factor(F, check_finite=False)
    if np.min(np.abs(np.diag(lu[0]))) == 0.0:
        raise ModelError(f"A has an eigenvalue at {infinity:+d}: the bilinear map is singular")
    Fi = scipy.linalg.lu_solve(lu, np.eye(n))
    X = Fi @ B
    Ac = np.eye(n) - 2.0 * Fi
    Bc = math.sqrt(2.0) * X
    Cc = math.sqrt(2.0) * (C @ Fi)
    Dc = D - C @ X
    return Ac, Bc, Cc, Dc
