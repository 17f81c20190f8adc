"""H-infinity norm of continuous-time LTI systems by Hamiltonian level-set iteration.

The peak gain ``||G||_inf = sup_w sigma_max(G(jw))`` of a stable continuous-time
state-space system is computed with the quadratically convergent level-set method
of

* S. Boyd and V. Balakrishnan, "A regularity result for the singular values of a
  transfer matrix and a quadratically convergent algorithm for computing its
  L-infinity norm", Systems & Control Letters 15 (1990) 1-7;
* N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H-infinity norm
  of a transfer function matrix", Systems & Control Letters 14 (1990) 287-293.

``gamma`` is a singular value of ``G(jw)`` iff ``jw`` is an eigenvalue of the
Hamiltonian ``H(gamma)`` below; each iteration evaluates ``sigma_max`` at the
midpoints of the intervals between the imaginary eigenvalues, which raises the lower
bound until ``H((1 + 2 rtol) gamma_lb)`` has no imaginary eigenvalue left.

This module does not use ``control.norm``: it was found wrong on a 2x2 closed loop of this
study.

Discrete-time systems (``sys.dt > 0`` or ``dt=True``) are dispatched to
:mod:`dostudy.lti.discrete` (bilinear map to this routine, certified by a unit-circle
symplectic-pencil level set); the continuous-time path is unchanged by that dispatch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..errors import InvalidParameterError
from .convert import as_ss, is_discrete
from .realize import balance_arrays

__all__ = ["hinf_norm", "spectral_abscissa", "is_hurwitz", "sigma_max", "HinfNormResult"]


@dataclass(frozen=True)
class HinfNormResult:
    """H-infinity norm with the frequency where it is attained.

    Attributes
    ----------
    norm : float
        ``||G||_inf`` (a value of ``sigma_max(G(j w))`` actually attained, so a lower
        bound within relative ``2 rtol`` of the supremum); ``inf`` if unstable.
    frequency : float
        Peak frequency [rad/s] (``inf`` if attained only as ``w -> inf``; ``nan`` if unstable).
    iterations : int
        Number of Hamiltonian eigenvalue problems solved.
    """

    norm: float
    frequency: float
    iterations: int


def spectral_abscissa(A) -> float:
    """Largest real part of the eigenvalues of ``A`` [rad/s]; ``-inf`` for an empty matrix."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return -math.inf
    if not np.all(np.isfinite(A)):
        raise InvalidParameterError("matrix contains NaN or inf; give a finite matrix")
    return float(np.max(np.linalg.eigvals(A).real))


def is_hurwitz(A, *, margin: float = 0.0) -> bool:
    """True iff every eigenvalue of ``A`` has real part ``< -margin`` [rad/s].

    Parameters
    ----------
    A : array_like
        Square state matrix (an empty matrix is Hurwitz).
    margin : float
        Required stability margin [rad/s], ``>= 0``.
    """
    if not (margin >= 0.0 and math.isfinite(margin)):
        raise InvalidParameterError(f"margin must be finite and >= 0, got {margin!r}")
    return spectral_abscissa(A) < -margin


def sigma_max(A, B, C, D, omegas) -> np.ndarray:
    """Largest singular value of ``G(jw) = C (jw I - A)^-1 B + D`` at each ``w`` [rad/s].

    ``w = inf`` gives ``sigma_max(D)``.
    """
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    out = np.empty(omegas.shape)
    n = A.shape[0]
    fin = np.isfinite(omegas)
    sd = np.linalg.norm(D, 2) if D.size else 0.0
    out[~fin] = sd
    if n == 0:
        out[fin] = sd
        return out
    w = omegas[fin]
    if w.size:
        M = 1j * w[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
        X = np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape))
        G = C[None, :, :] @ X + D[None, :, :]
        out[fin] = np.linalg.svd(G, compute_uv=False)[:, 0]
    return out


def _hamiltonian(A, B, C, D, gamma):
    """Hamiltonian whose imaginary eigenvalues ``jw`` mark ``gamma`` in ``sigma(G(jw))``."""
    m = B.shape[1]
    p = C.shape[0]
    g2 = gamma * gamma
    R = D.T @ D - g2 * np.eye(m)
    S = D @ D.T - g2 * np.eye(p)
    Ri = np.linalg.solve(R, np.eye(m))
    Si = np.linalg.solve(S, np.eye(p))
    H11 = A - B @ Ri @ D.T @ C
    H12 = -gamma * B @ Ri @ B.T
    H21 = gamma * C.T @ Si @ C
    H22 = -A.T + C.T @ D @ Ri @ B.T
    return np.block([[H11, H12], [H21, H22]])


def hinf_norm(
    sys,
    *,
    rtol: float = 1e-6,
    return_frequency: bool = False,
    imag_tol: float = 1e-5,
    max_iter: int = 60,
    n_grid: int = 40,
):
    """H-infinity norm of a continuous-time or discrete-time state-space system (MIMO).

    A discrete-time ``sys`` (``dt > 0``, or ``dt=True`` taken as 1) is handled by
    :func:`dostudy.lti.discrete.hinf_norm_discrete` (``sup`` over the unit circle; frequency
    ``theta / dt`` [rad/s], ``inf`` when ``spectral_radius(A) >= 1``).  The rest of this
    docstring describes the continuous-time routine.

    Level-set (Hamiltonian imaginary-eigenvalue) iteration of Boyd-Balakrishnan and
    Bruinsma-Steinbuch, started from a lower bound evaluated at ``w = 0``, ``w = inf``,
    the natural frequencies of the poles and a log grid. The realization is first
    scaled in frequency (``s -> s / w0``, ``w0`` the geometric mean of the nonzero pole
    magnitudes) and balanced (diagonal similarity), which leaves the norm unchanged.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system (or discrete-time, see above), any number of inputs and outputs.
    rtol : float
        Relative accuracy: the result ``g`` satisfies ``g <= ||G||_inf <= (1 + 2 rtol) g``.
    return_frequency : bool
        If True return ``(norm, peak_frequency)``, the frequency in [rad/s].
    imag_tol : float
        An eigenvalue ``lam`` of the Hamiltonian counts as imaginary when
        ``|Re lam| <= imag_tol * max(1, |lam|)`` (frequency-scaled units). Spurious
        candidates are harmless: each one is checked by evaluating ``sigma_max``; a tolerance
        that is too tight is not: near the peak the two crossing eigenvalues are nearly double
        and come out with relative real parts of ``sqrt(eps)`` size (3e-7 was measured), so
        ``1e-7`` stopped the iteration 6e-5 below the norm.  Default ``1e-5``.  At the end the
        peak is also polished by a bounded scalar maximization of ``sigma_max`` (it can only
        raise the lower bound).
    max_iter : int
        Maximum number of level-set iterations (each is one ``2n x 2n`` eigenproblem).
    n_grid : int
        Number of log-spaced frequencies of the initial lower bound.

    Returns
    -------
    float or tuple of float
        ``||G||_inf`` (``numpy.inf`` if ``A`` is not Hurwitz, i.e. a pole with
        ``Re >= 0``: the norm is then not finite as an H-infinity norm), and with
        ``return_frequency`` the peak frequency [rad/s] (``inf`` when the peak is
        only approached as ``w -> inf``, ``nan`` for an unstable system).

    Raises
    ------
    ModelError
        ``sys`` is not an LTI system.
    InvalidParameterError
        NaN/inf in the system or invalid tolerances.

    Examples
    --------
    A resonance with damping 0.1: peak ``1 / (2 zeta sqrt(1 - zeta^2))`` at ``sqrt(1 - 2 zeta^2)``:

    >>> import math
    >>> import control
    >>> from dostudy.lti.hinfnorm import hinf_norm
    >>> g, w = hinf_norm(control.tf([1.0], [1.0, 0.2, 1.0]), return_frequency=True)
    >>> round(float(g), 4), round(1.0 / (0.2 * math.sqrt(0.99)), 4), round(float(w), 3)
    (5.0252, 5.0252, 0.99)
    """
    res = hinf_norm_details(sys, rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid)
    if return_frequency:
        return res.norm, res.frequency
    return res.norm


def check_norm_options(rtol: float, imag_tol: float, max_iter: int, n_grid: int) -> None:
    """Validate the options shared by the continuous and the discrete H-infinity norm."""
    if not (0.0 < rtol < 0.1):
        raise InvalidParameterError(f"rtol must be in (0, 0.1), got {rtol!r}")
    if not (0.0 < imag_tol < 1e-2):
        raise InvalidParameterError(f"imag_tol must be in (0, 1e-2), got {imag_tol!r}")
    if max_iter < 1 or n_grid < 0:
        raise InvalidParameterError("max_iter must be >= 1 and n_grid >= 0")


def hinf_norm_details(
    sys, *, rtol: float = 1e-6, imag_tol: float = 1e-5, max_iter: int = 60, n_grid: int = 40
) -> HinfNormResult:
    """As :func:`hinf_norm`, returning a :class:`HinfNormResult` (norm, frequency, iterations).

    For a discrete-time ``sys`` the result is a
    :class:`~dostudy.lti.discrete.DiscreteHinfNormResult` (also ``theta`` [rad/sample], ``dt``,
    ``route``), from :func:`~dostudy.lti.discrete.hinf_norm_discrete_details`.
    """
    if is_discrete(sys):
        from .discrete import hinf_norm_discrete_details

        return hinf_norm_discrete_details(sys, rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid)
    check_norm_options(rtol, imag_tol, max_iter, n_grid)
    sys = as_ss(sys, "sys")
    A = np.atleast_2d(np.asarray(sys.A, dtype=float)).reshape(sys.nstates, sys.nstates)
    B = np.asarray(sys.B, dtype=float).reshape(sys.nstates, sys.ninputs)
    C = np.asarray(sys.C, dtype=float).reshape(sys.noutputs, sys.nstates)
    D = np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs)
    n = A.shape[0]
    if sys.ninputs == 0 or sys.noutputs == 0:
        return HinfNormResult(0.0, 0.0, 0)
    if n == 0:
        return HinfNormResult(float(np.linalg.norm(D, 2)), 0.0, 0)
    poles = np.linalg.eigvals(A)
    if np.max(poles.real) >= 0.0:
        return HinfNormResult(math.inf, math.nan, 0)

    # frequency scaling s -> s/w0 and diagonal balancing (norm-invariant)
    mags = np.abs(poles)
    mags = mags[mags > 0]
    w0 = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    As, Bs, Cs, _ = balance_arrays(A / w0, B / w0, C)
    ps = poles / w0

    # initial lower bound
    cand = [0.0, math.inf]
    cand += list(np.abs(ps))
    cand += list(np.abs(ps.imag[ps.imag > 0]))
    if n_grid:
        lo = max(np.min(np.abs(ps)), 1e-12) / 100.0
        hi = np.max(np.abs(ps)) * 100.0
        cand += list(np.geomspace(lo, hi, n_grid))
    cand = np.asarray(cand)
    vals = sigma_max(As, Bs, Cs, D, cand)
    k = int(np.argmax(vals))
    g_lb, w_pk = float(vals[k]), float(cand[k])
    if g_lb == 0.0:
        return HinfNormResult(0.0, 0.0, 0)
    sd = np.linalg.norm(D, 2)

    it = 0
    while it < max_iter:
        it += 1
        gam = (1.0 + 2.0 * rtol) * g_lb
        if gam <= sd * (1.0 + 1e-14):
            # cannot happen: g_lb >= sigma_max(D) (evaluated at w = inf)
            gam = sd * (1.0 + 2.0 * rtol)
        ev = np.linalg.eigvals(_hamiltonian(As, Bs, Cs, D, gam))
        on_axis = np.abs(ev.real) <= imag_tol * np.maximum(1.0, np.abs(ev))
        ws = np.sort(np.unique(np.abs(ev[on_axis].imag)))
        if ws.size == 0:
            break
        pts = list(ws)
        if ws.size > 1:
            pts += list(0.5 * (ws[:-1] + ws[1:]))
        pts = np.asarray(pts)
        vals = sigma_max(As, Bs, Cs, D, pts)
        k = int(np.argmax(vals))
        if vals[k] <= g_lb * (1.0 + 0.5 * rtol):
            break  # only spurious near-axis eigenvalues: no level above (1 + rtol/2) g_lb
        g_lb, w_pk = float(vals[k]), float(pts[k])
    g_lb, w_pk = _polish_peak(As, Bs, Cs, D, g_lb, w_pk)
    return HinfNormResult(g_lb, w_pk * w0 if math.isfinite(w_pk) else math.inf, it)


def _polish_peak(A, B, C, D, g_lb: float, w_pk: float) -> tuple[float, float]:
    """Raise the lower bound by a bounded maximization of ``sigma_max`` around ``w_pk`` (log scale).

    The level-set iteration ends when the Hamiltonian shows no imaginary eigenvalue at
    ``(1 + 2 rtol) g_lb``; an eigenvalue computed too far off the axis can end it early, and
    this local search recovers the peak (every value it returns is an attained ``sigma_max``).
    """
    if not (math.isfinite(w_pk) and w_pk > 0):
        return g_lb, w_pk
    x0 = math.log(w_pk)

    def neg(x: float) -> float:
        return -float(sigma_max(A, B, C, D, np.array([math.exp(x)]))[0])

    res = scipy.optimize.minimize_scalar(neg, bounds=(x0 - 0.5, x0 + 0.5), method="bounded",
                                         options={"xatol": 1e-10})
    if -res.fun > g_lb:
        return float(-res.fun), float(math.exp(res.x))
    return g_lb, w_pk
