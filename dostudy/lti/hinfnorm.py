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

Discrete time
-------------
The peak gain ``sup_theta sigma_max(G(e^{j theta}))``, ``theta`` in [rad/sample], of a stable
discrete system (``sys.dt > 0`` or ``dt=True``, taken as 1 s) is computed by the same entry point,
:func:`hinf_norm` (or :func:`hinf_norm_discrete`), from the unit-circle tools of
:mod:`dostudy.lti.discrete`.

Method (``method="auto"``):

1. **Exact bilinear (Cayley) map** to continuous time.  ``z = (1 + s)/(1 - s)`` maps the
   unit circle onto the imaginary axis (``theta = 2 atan(w)``) and the open unit disc onto
   the open left half plane, so the continuous system

   ``Ac = I - 2 F^-1,  Bc = sqrt(2) F^-1 B,  Cc = sqrt(2) C F^-1,  Dc = D - C F^-1 B``,
   ``F = A + I``,

   has ``Gc(j w) = G(e^{j 2 atan w})`` exactly and the same H-infinity norm; its norm is
   computed by the continuous level set above.
   The map needs ``A + I`` invertible, and it is ill-conditioned when an eigenvalue of ``A``
   is near ``-1`` (a continuous pole near ``-2/|lambda + 1|``).  A real Moebius map of the
   unit circle onto the imaginary axis must send ``+1`` or ``-1`` to infinity (real
   coefficients keep the real axis, which meets the circle only at ``+-1``; a rotation
   ``z -> e^{j phi} z`` would make the matrices complex), so the other choice is the map of
   ``G(-z)`` (realization ``(-A, B, -C, D)``, ``theta = pi - 2 atan(w)``), which sends ``+1``
   to infinity.  The map whose point at infinity is farther from the eigenvalues of ``A`` is
   used.  When both ``+1`` and ``-1`` are within ``1e-3`` of the spectrum, the bilinear step is
   skipped and step 2 runs alone from a grid lower bound.
2. **Symplectic-pencil level set on the unit circle** (the discrete form of
   Boyd-Balakrishnan / Bruinsma-Steinbuch): ``gamma`` is a singular value of
   ``G(e^{j theta})`` iff ``e^{j theta}`` is a generalized eigenvalue of the pencil
   ``M - z N`` (:func:`_pencil`; it needs no inverse of ``A``, ``A + I`` or
   ``gamma^2 I - D^T D``).  Started from the value found in step 1 *re-evaluated on the
   discrete system*, one eigenproblem at ``(1 + 2 rtol) gamma`` normally certifies it; when
   it does not, the iteration goes on (midpoints of the arcs) until it does.

``method="cayley"`` runs step 1 only (then the polish), ``method="pencil"`` step 2 only;
they are independent, which the tests use.  Every reported norm is a value of
``sigma_max(G(e^{j theta}))`` actually evaluated on the discrete system at the reported
``theta``: a lower bound within relative ``2 rtol`` of the supremum.

Unstable systems follow the continuous convention (``inf``
for a pole with ``Re >= 0`` even if it is uncontrollable): ``inf`` at ``theta = nan`` when
``spectral_radius(A) >= 1`` (a pole on the unit circle, e.g. exactly at ``-1``, counts as
unstable; it maps to a pole at infinity / on the axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize

from ..errors import InvalidParameterError
from .balance import balance_arrays
from .convert import as_ss, finite_ss_matrices, is_discrete
from .discrete import cayley_to_continuous, sample_time, sigma_max_unit_circle

__all__ = ["hinf_norm", "spectral_abscissa", "is_hurwitz", "sigma_max", "HinfNormResult", "hinf_norm_details",
           "DiscreteHinfNormResult", "hinf_norm_discrete", "hinf_norm_discrete_details"]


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
    :func:`hinf_norm_discrete` (``sup`` over the unit circle; frequency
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
    :class:`DiscreteHinfNormResult` (also ``theta`` [rad/sample], ``dt``,
    ``route``), from :func:`hinf_norm_discrete_details`.
    """
    if is_discrete(sys):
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


# --------------------------------------------------------------------------------------
# discrete time: the unit circle
# --------------------------------------------------------------------------------------
#: Below this distance of both +1 and -1 to the spectrum of A, "auto" skips the bilinear map.
CAYLEY_MIN_DISTANCE = 1e-3
METHODS = ("auto", "cayley", "pencil")


@dataclass(frozen=True)
class DiscreteHinfNormResult(HinfNormResult):
    """Discrete-time H-infinity norm with the peak frequency in both units.

    Attributes
    ----------
    norm : float
        ``||G||_inf`` (an attained value, within relative ``2 rtol`` of the supremum);
        ``inf`` if ``spectral_radius(A) >= 1``.
    frequency : float
        Peak frequency [rad/s], ``theta / dt`` (``nan`` if unstable).
    iterations : int
        Eigenproblems solved: continuous Hamiltonian ones plus unit-circle pencil ones.
    theta : float
        Peak frequency [rad/sample] in ``[0, pi]`` (``nan`` if unstable).
    dt : float
        Sample time [s] (1.0 for ``dt=True``).
    route : str
        ``"cayley(-1)"`` / ``"cayley(+1)"`` (the point of the circle sent to infinity),
        suffixed ``"+pencil"`` when certified by the pencil; ``"pencil"`` alone; ``"static"``,
        ``"unstable"``.
    """

    theta: float
    dt: float
    route: str


def _pencil(A, B, C, D):
    """``(M, N)``: ``1`` is a singular value of ``G(z)``, ``|z| = 1``, iff ``det(M - z N) = 0``.

    Unknowns ``(x, p, u, v)`` with ``z x = A x + B u``, ``p = z (A^T p + C^T v)``,
    ``C x + D u = v``, ``B^T p + D^T v = u`` (``G u = v``, ``G(z)^* v = u`` on the circle,
    where ``conj(z) = 1/z``).  The eigenvalues come in pairs ``z, 1/conj(z)``; the rows of the
    algebraic part give infinite eigenvalues, a singular ``A`` gives pairs ``0, inf``.
    """
    n, m = B.shape
    p = C.shape[0]
    In, Im, Ip = np.eye(n), np.eye(m), np.eye(p)
    Z = np.zeros
    M = np.block(
        [
            [A, Z((n, n)), B, Z((n, p))],
            [Z((n, n)), In, Z((n, m)), Z((n, p))],
            [C, Z((p, n)), D, -Ip],
            [Z((m, n)), B.T, -Im, D.T],
        ]
    )
    N = np.block(
        [
            [In, Z((n, n)), Z((n, m)), Z((n, p))],
            [Z((n, n)), A.T, Z((n, m)), C.T],
            [Z((p + m, 2 * n + m + p))],
        ]
    )
    return M, N


def _unit_circle_angles(A, B, C, D, gamma: float, tol: float) -> np.ndarray:
    """Sorted angles in ``[0, pi]`` of the pencil eigenvalues within ``tol`` of the unit circle.

    At level ``gamma``: the realization is scaled to ``G / gamma`` (``B, C`` by ``gamma^-1/2``).
    """
    s = 1.0 / math.sqrt(gamma)
    M, N = _pencil(A, B * s, C * s, D / gamma)
    ab = scipy.linalg.eig(M, N, right=False, homogeneous_eigvals=True, check_finite=False)
    al, be = ab[0], ab[1]
    ma, mb = np.abs(al), np.abs(be)
    big = np.maximum(ma, mb)
    on = (big > 0) & (np.abs(ma - mb) <= tol * big) & (mb > 0)
    return np.sort(np.unique(np.abs(np.angle(al[on] * np.conj(be[on])))))


def _polish(A, B, C, D, poles, g: float, th: float) -> tuple[float, float]:
    """Bounded local maximization of ``sigma_max`` around an interior ``th``; only accepts a rise.

    The window is the distance from ``e^{j th}`` to the nearest pole (the width of a resonance
    there), at most 0.5 rad.  The endpoints ``0`` and ``pi`` are left as they are.
    """
    if not (0.0 < th < math.pi):
        return g, th
    d = float(np.min(np.abs(np.exp(1j * th) - poles))) if poles.size else 0.5
    d = min(max(d, 1e-12), 0.5)
    lo, hi = max(0.0, th - d), min(math.pi, th + d)

    def neg(t: float) -> float:
        return -float(sigma_max_unit_circle(A, B, C, D, [t])[0])

    res = scipy.optimize.minimize_scalar(
        neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * max(1.0, th)}
    )
    if -res.fun > g:
        return float(-res.fun), float(res.x)
    return g, th


def _level_set(A, B, C, D, g_lb, th_pk, *, rtol, tol, max_iter):
    """Unit-circle level-set iteration from the attained lower bound ``g_lb`` at ``th_pk``."""
    it = 0
    while it < max_iter:
        it += 1
        ths = _unit_circle_angles(A, B, C, D, (1.0 + 2.0 * rtol) * g_lb, tol)
        if ths.size == 0:
            break
        pts = ths if ths.size == 1 else np.concatenate([ths, 0.5 * (ths[:-1] + ths[1:])])
        vals = sigma_max_unit_circle(A, B, C, D, pts)
        k = int(np.argmax(vals))
        if vals[k] <= g_lb * (1.0 + 0.5 * rtol):
            break  # only spurious near-circle eigenvalues
        g_lb, th_pk = float(vals[k]), float(pts[k])
    return g_lb, th_pk, it


def hinf_norm_discrete_details(
    sys,
    *,
    rtol: float = 1e-6,
    imag_tol: float = 1e-5,
    max_iter: int = 60,
    n_grid: int = 40,
    method: str = "auto",
) -> DiscreteHinfNormResult:
    """As :func:`hinf_norm_discrete`, returning a :class:`DiscreteHinfNormResult`."""
    check_norm_options(rtol, imag_tol, max_iter, n_grid)
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    dt = sample_time(sys)
    A, B, C, D = finite_ss_matrices(sys)
    n = A.shape[0]

    def result(g, th, it, route):
        return DiscreteHinfNormResult(float(g), th / dt, int(it), float(th), dt, route)

    if B.shape[1] == 0 or C.shape[0] == 0:
        return result(0.0, 0.0, 0, "static")
    if n == 0:
        return result(np.linalg.norm(D, 2), 0.0, 0, "static")
    poles = np.linalg.eigvals(A)
    if np.max(np.abs(poles)) >= 1.0:
        return result(math.inf, math.nan, 0, "unstable")
    A, B, C, _ = balance_arrays(A, B, C)  # exact diagonal similarity (powers of 2)

    d_minus = float(np.min(np.abs(poles + 1.0)))
    d_plus = float(np.min(np.abs(poles - 1.0)))
    use_cayley = method == "cayley" or (method == "auto" and max(d_minus, d_plus) >= CAYLEY_MIN_DISTANCE)
    it = 0
    if use_cayley:
        infinity = -1 if d_minus >= d_plus else 1
        Ac, Bc, Cc, Dc = cayley_to_continuous(A, B, C, D, infinity=infinity)
        cres = hinf_norm_details(
            control.ss(Ac, Bc, Cc, Dc), rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid
        )
        it += cres.iterations
        half = 2.0 * math.atan(cres.frequency) if math.isfinite(cres.frequency) else math.pi
        th0 = half if infinity == -1 else math.pi - half
        th0 = min(max(th0, 0.0), math.pi)
        # the value reported is the discrete system's own, at the mapped frequency
        cand = np.array([th0, 0.0, math.pi])
        route = f"cayley({infinity:+d})"
    else:
        ang = np.abs(np.angle(poles))
        cand = np.concatenate([[0.0, math.pi], ang, np.linspace(0.0, math.pi, n_grid + 2)[1:-1]])
        route = "pencil"
    vals = sigma_max_unit_circle(A, B, C, D, cand)
    k = int(np.argmax(vals))
    g, th = float(vals[k]), float(cand[k])
    if g == 0.0:
        return result(0.0, 0.0, it, route)
    if method != "cayley":
        g, th, it_p = _level_set(A, B, C, D, g, th, rtol=rtol, tol=imag_tol, max_iter=max_iter)
        it += it_p
        if route != "pencil":
            route += "+pencil"
    g, th = _polish(A, B, C, D, poles, g, th)
    return result(g, th, it, route)


def hinf_norm_discrete(
    sys,
    *,
    rtol: float = 1e-6,
    return_frequency: bool = False,
    method: str = "auto",
    imag_tol: float = 1e-5,
    max_iter: int = 60,
    n_grid: int = 40,
):
    """H-infinity norm of a discrete-time state-space system (MIMO), ``sup_theta sigma_max(G(e^{j theta}))``.

    :func:`dostudy.lti.hinfnorm.hinf_norm` dispatches here for ``sys.dt > 0`` (or
    ``dt=True``); see the module docstring for the method and its edge cases.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Discrete-time system (``dt > 0`` [s], or ``True`` = unspecified, taken as 1).
    rtol : float
        Relative accuracy: ``g <= ||G||_inf <= (1 + 2 rtol) g``.
    return_frequency : bool
        If True return ``(norm, peak_frequency)``, the frequency in [rad/s] (``theta / dt``;
        :func:`hinf_norm_discrete_details` also gives ``theta`` [rad/sample]).
    method : {"auto", "cayley", "pencil"}
        ``"auto"``: bilinear map, then certified on the unit-circle pencil; the others run one
        step alone.
    imag_tol : float
        Tolerance of the continuous routine for imaginary eigenvalues, and of the pencil for
        ``||z| - 1|`` (spurious candidates are checked by evaluation).
    max_iter, n_grid : int
        As in :func:`dostudy.lti.hinfnorm.hinf_norm` (``n_grid``: also the linear grid of the
        pencil's starting bound).

    Returns
    -------
    float or tuple of float
        ``||G||_inf`` (``inf`` if ``spectral_radius(A) >= 1``), and the peak frequency
        [rad/s] (``nan`` if unstable).

    Examples
    --------
    ``0.5 / (z - 0.9)`` peaks at ``theta = 0`` with ``0.5 / (1 - 0.9) = 5``:

    >>> import control
    >>> g, w = hinf_norm_discrete(control.tf([0.5], [1.0, -0.9], 0.01), return_frequency=True)
    >>> round(g, 6), w
    (5.0, 0.0)
    """
    res = hinf_norm_discrete_details(
        sys, rtol=rtol, imag_tol=imag_tol, max_iter=max_iter, n_grid=n_grid, method=method
    )
    if return_frequency:
        return res.norm, res.frequency
    return res.norm
